"""Checking the experiment commands' flags: one line naming the flag and what is allowed.

Flags are read as text by argparse and checked here, so every message has the same form
(``--trials: must be a whole number >= 1 (got '0')``) and is raised as ``ConfigError``,
which the command line turns into one line and exit status 2.
"""

from __future__ import annotations

import argparse

from patchsort.config import ConfigError


def whole(text: str | None, flag: str, low: int = 1, high: int | None = None) -> int | None:
    """``text`` as an int in [low, high], or None if the flag was not given."""
    if text is None:
        return None
    try:
        value = int(str(text).strip())
    except ValueError:
        value = None
    if value is None or value < low or (high is not None and value > high):
        allowed = f">= {low}" if high is None else f"from {low} to {high}"
        raise ConfigError(f"{flag}: must be a whole number {allowed} (got {text!r})")
    return value


def int_list(text: str | None, flag: str, low: int = 0, high: int = 64) -> tuple[int, ...] | None:
    """``"2,3,4,5"`` -> (2, 3, 4, 5); empty lists, repeats and values out of range refused."""
    if text is None:
        return None
    items = [s.strip() for s in text.split(",") if s.strip()]
    if not items:
        raise ConfigError(f"{flag}: give one or more whole numbers from {low} to {high}, "
                          "e.g. 2,3,4,5")
    values = []
    for item in items:
        try:
            v = int(item)
        except ValueError:
            v = None
        if v is None or not low <= v <= high:
            raise ConfigError(f"{flag}: {item!r} is not a whole number from {low} to {high}")
        values.append(v)
    if len(set(values)) != len(values):
        raise ConfigError(f"{flag}: a value is repeated ({text})")
    return tuple(values)


def name_list(text: str | None, flag: str) -> tuple[str, ...] | None:
    """``"proximal,seeker"`` -> names; empty lists and repeats refused."""
    if text is None:
        return None
    items = tuple(s.strip() for s in text.split(",") if s.strip())
    if not items:
        raise ConfigError(f"{flag}: give one or more names separated by commas")
    if len(set(items)) != len(items):
        raise ConfigError(f"{flag}: a name is repeated ({text})")
    return items


def add_run_flags(p: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    """Flags every experiment command shares: seeds, workers, scheduler, progress, and
    whether trials of another patchsort version may join a folder (on a parser, or on a
    group of one: ``bench --stability``)."""
    p.add_argument("--seed-base", metavar="N", help="seed of the first trial of every cell; "
                   "trial i uses seed N + i (default 0)")
    p.add_argument("--workers", metavar="N", help="local worker processes (default: all cores; "
                   "1 runs in this process)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run the trials on a running Dask "
                   "scheduler, e.g. tcp://head:8786 (see patchsort.experiments.sweep)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--allow-mixed-versions", action="store_true",
                   help="add trials to a folder that holds trials of another patchsort "
                   "version (refused by default; the report then says it is mixed)")


def run_options(args: argparse.Namespace) -> dict[str, object]:
    """Checked workers / scheduler / progress / mixed-versions options for
    ``run_experiment``."""
    workers = whole(args.workers, "--workers", 1, 1024)
    scheduler = args.scheduler
    if scheduler is not None:
        scheduler = scheduler.strip()
        if not scheduler:
            raise ConfigError("--scheduler: give a scheduler address, e.g. tcp://head:8786")
        if workers is not None:
            raise ConfigError("--workers: not used with --scheduler (the cluster's workers run "
                              "the trials); give one or the other")
    return {"workers": workers, "scheduler": scheduler, "progress": not args.quiet,
            "allow_mixed_versions": bool(getattr(args, "allow_mixed_versions", False))}
