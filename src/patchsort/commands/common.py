"""Flags shared by the commands that build one trial's config (run, snapshot, view)."""

from __future__ import annotations

import argparse
from typing import Any

from patchsort.config import Config, ConfigError, parse_sets
from patchsort.layouts import layout_overrides, shipped_layouts


def add_config_flags(p: argparse.ArgumentParser, *, steps: bool = True) -> None:
    p.add_argument("--config", metavar="FILE", help="TOML config file (defaults: the paper)")
    p.add_argument("--robots", type=int, metavar="N", help="number of robots (robots.count)")
    p.add_argument("--controller", metavar="NAME", help="controller.name, e.g. seeker, proximal")
    p.add_argument("--seed", type=int, help="trial seed (experiment.seed)")
    p.add_argument("--layout", metavar="NAME|FILE",
                   help="start from a shipped layout (" + ", ".join(shipped_layouts())
                   + ") or a TOML file's [layout] section; replaces the config's [layout]")
    if steps:
        p.add_argument("--steps", type=int, help="control steps (experiment.steps)")
    p.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                   help="override any config field, e.g. --set camera.width=320 (repeatable)")


def load_config(path: str) -> Config:
    """``Config.load`` with a file that cannot be read as text (not UTF-8, a folder, no
    permission) reported as one line naming ``--config``, like a missing one."""
    try:
        return Config.load(path)
    except UnicodeDecodeError as err:
        raise ConfigError(f"--config: {path}: not a text file (not UTF-8 at byte "
                          f"{err.start})") from None
    except OSError as err:
        raise ConfigError(f"--config: {path}: cannot be read ({err.strerror})") from None


def config_from_args(args: argparse.Namespace) -> Config:
    """The config file (or the paper's defaults) with the flags applied, validated: the
    ``--layout`` section first, then ``--set`` fields, then the named flags."""
    config = load_config(args.config) if args.config else Config.paper()
    layout = getattr(args, "layout", None)
    overrides = layout_overrides(layout) if layout is not None else {}
    overrides.update(parse_sets(args.set))  # --set may still change a layout field
    flag_fields = {"robots": "robots.count", "controller": "controller.name",
                   "seed": "experiment.seed", "steps": "experiment.steps"}
    for flag, field in flag_fields.items():
        value = getattr(args, flag, None)
        if value is not None:
            overrides[field] = value
    return config.with_overrides(overrides) if overrides else config


def own_sets(args: argparse.Namespace, own: dict[str, str], where: str) -> dict[str, Any]:
    """The ``--set`` overrides of ``args``, refusing any of the fields ``own`` maps to the
    flag that sets them in this command (``where``: "in a comparison", ...): one line naming
    the field and the flag to use."""
    overrides = parse_sets(args.set)
    for name, flag in own.items():
        if name in overrides:
            raise ConfigError(f"--set {name}: set by {flag} {where}; use {flag}")
    return overrides


def base_config(args: argparse.Namespace, own: dict[str, str], where: str) -> Config:
    """The base config (``--config`` or the paper's) with ``--set`` applied, checked, none of
    it setting a field that one of the command's own flags sets (``own_sets``)."""
    config = load_config(args.config) if args.config else Config.paper()
    return with_sets(config, own_sets(args, own, where))


def with_sets(config: Config, overrides: dict[str, Any]) -> Config:
    """``config`` with the ``--set`` overrides applied; a bad one is one ``--set`` line."""
    if not overrides:
        return config
    try:
        return config.with_overrides(overrides)
    except ConfigError as err:
        raise ConfigError("--set " + str(err).removeprefix("flags: ")) from None
