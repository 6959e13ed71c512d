"""Starting layouts: the ones shipped with the package and ``[layout]`` sections of TOML files.

``--layout NAME|FILE`` (``run``, ``snapshot``, ``view``, the stability benchmark) replaces the
config's ``[layout]`` section with a shipped layout (``sorted``: one compact cluster per
colour) or with the ``[layout]`` section of a TOML file, so a trial can start from a chosen
table without writing a whole config. A value with a ``/`` or ending in ``.toml`` is a file;
anything else is a shipped name. Bad input raises ``ConfigError`` (one line, exit status 2).
"""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from patchsort.config import ConfigError, LayoutConfig, describe_error

#: folder of the shipped layouts inside the package, one ``NAME.toml`` each
SHIPPED = ("data", "layouts")


def shipped_layouts() -> list[str]:
    """Names of the layouts that ship with the package, sorted."""
    folder = resources.files("patchsort").joinpath(*SHIPPED)
    if not folder.is_dir():
        return []
    return sorted(p.name.removesuffix(".toml") for p in folder.iterdir()
                  if p.name.endswith(".toml"))


def is_file_spec(spec: str) -> bool:
    """Whether ``--layout`` names a file (has a ``/`` or ends in ``.toml``), not a shipped name."""
    return "/" in spec or "\\" in spec or spec.endswith(".toml")


def _read_text(spec: str, flag: str) -> tuple[str, str]:
    """(TOML text, name for messages) of a shipped layout or a layout file."""
    if is_file_spec(spec):
        path = Path(spec)
        if not path.is_file():
            raise ConfigError(f"{flag}: no such file: {spec}")
        return path.read_text(), str(path)
    names = shipped_layouts()
    if spec not in names:
        raise ConfigError(f"{flag}: {spec!r} is not a shipped layout (choose from "
                          f"{', '.join(names) or 'none'}) nor a file (give a path ending "
                          "in .toml)")
    text = resources.files("patchsort").joinpath(*SHIPPED, f"{spec}.toml").read_text()
    return text, spec


def load_layout(spec: str, flag: str = "--layout") -> LayoutConfig:
    """The validated ``[layout]`` section of a shipped layout (by name) or of a TOML file."""
    text, source = _read_text(spec, flag)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ConfigError(f"{flag}: {source}: not valid TOML: {err}") from None
    section = data.get("layout")
    if not isinstance(section, dict):
        raise ConfigError(f"{flag}: {source} has no [layout] section")
    if section.get("pucks") is None and section.get("robots") is None:
        raise ConfigError(f"{flag}: {source}: [layout] gives neither pucks nor robots")
    try:
        return LayoutConfig.model_validate(section)
    except ValidationError as err:
        raise ConfigError(f"{flag}: {source}: layout.{describe_error(err)}") from None


def layout_overrides(spec: str, flag: str = "--layout") -> dict[str, Any]:
    """Dotted config overrides that replace the whole ``[layout]`` section with ``spec``'s
    (robots not given there are placed by the seed, as without a layout)."""
    layout = load_layout(spec, flag)
    return {"layout.pucks": layout.pucks, "layout.robots": layout.robots}
