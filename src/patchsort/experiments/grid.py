"""An experiment as data: a base config, a grid of field values and seeds -> a task list.

``--grid robots=2,3,4,5 --grid controller.colour_back_up.tau_match=0.2,0.25`` becomes two
axes; every combination of their values runs ``trials`` times with seeds ``seed_base``,
``seed_base + 1``, ... (the same seeds in every cell, so cells differ only by the grid).
``robots`` is short for ``robots.count`` and ``controller`` for ``controller.name``.
The experiment's manifest (``ExperimentSpec.manifest``) identifies it in a store folder;
its ``report`` member (written only when it is not the default ``"paper"``) says which
report ``patchsort report`` rebuilds: ``"compare"`` for ``patchsort compare``'s stores,
``"stability"`` for the stability benchmark's. Two more members, written only when they
leave their defaults, say how the trials run: ``placement`` (``"clear"``: robots placed
clear of the pucks, per seed, into each task's config; ``experiments.placement``) and
``damage`` (``true``: each trial also tallies the behaviour episodes that took pucks out
of clusters; ``experiments.damage``). Left out at their defaults, the manifests of
reproduce, sweep and compare stores stay byte for byte what they were.
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass
from typing import Any

from patchsort.config import Config, ConfigError, parse_value
from patchsort.control.registry import check_controller, controller_names, names_a_file
from patchsort.experiments.placement import PLACEMENTS, placed
from patchsort.outputs import fmt

#: short names accepted in --grid, and the group columns every table starts with
ALIASES = {"controller": "controller.name", "robots": "robots.count"}
SHORT = {v: k for k, v in ALIASES.items()}
MANIFEST_FORMAT = "patchsort-experiment/1"
#: the report kinds a store may ask for: the reproduction's, the comparison's, the stability
#: benchmark's
REPORTS = ("paper", "compare", "stability")
#: longest grid value, as text: values name the trial files (a file name has 255 bytes)
MAX_VALUE_TEXT = 40


def value_text(value: Any) -> str:
    """A grid value as text for file names, tables and labels."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, int | float):
        return fmt(value)
    return str(value)


@dataclass(frozen=True)
class Axis:
    """One grid dimension: a dotted config field and the values it takes."""

    field: str
    values: tuple[Any, ...]

    @property
    def name(self) -> str:
        """The column name: ``controller``, ``robots``, or the dotted field."""
        return SHORT.get(self.field, self.field)


@dataclass(frozen=True)
class Task:
    """One trial to run: its grid values, seed and resolved config (TOML, picklable), and
    whether the trial tallies damage (``experiments.damage``) besides its metrics."""

    key: str
    params: tuple[tuple[str, Any], ...]
    seed: int
    config_toml: str
    damage: bool = False

    def config(self) -> Config:
        return Config.from_toml(self.config_toml, source=f"task {self.key}")


def parse_grid(items: list[str], flag: str = "--grid") -> list[Axis]:
    """``["robots=2,3", "controller.x=0.2,0.3"]`` -> axes; one-line errors naming the flag."""
    axes: list[Axis] = []
    for item in items:
        if "=" not in item:
            raise ConfigError(f"{flag} {item!r}: must look like FIELD=V1,V2,... "
                              "(e.g. robots=2,3,4,5)")
        name, text = (s.strip() for s in item.split("=", 1))
        values = tuple(parse_value(v.strip()) for v in text.split(",") if v.strip())
        if not values:
            raise ConfigError(f"{flag} {name}: give one or more values, e.g. {name}=1,2")
        field = ALIASES.get(name, name)
        if any(a.field == field for a in axes):
            raise ConfigError(f"{flag} {name}: given twice; put all its values in one --grid")
        if len(set(map(value_text, values))) != len(values):
            raise ConfigError(f"{flag} {name}: a value is repeated")
        long = next((v for v in values if len(value_text(v)) > MAX_VALUE_TEXT), None)
        if long is not None:
            raise ConfigError(f"{flag} {name}: {value_text(long)[:20]}...: a value must be at "
                              f"most {MAX_VALUE_TEXT} characters (it names the trial files)")
        axes.append(Axis(field, values))
    return axes


def check_axes(base: Config, axes: list[Axis], flags: dict[str, str] | None = None) -> None:
    """Validate every grid value against the config schema and the controller registry.

    Args:
        base: the config the grid modifies.
        axes: the grid.
        flags: the flag to name in errors, per field (default ``--grid``).
    """
    flags = flags or {}
    names = controller_names()
    if (names_a_file(base.controller.name)
            and not any(a.field == "controller.name" for a in axes)):
        check_controller(base.controller.name)
    for axis in axes:
        flag = flags.get(axis.field, f"--grid {axis.name}")
        for value in axis.values:
            if axis.field == "controller.name" and value not in names:
                if not names_a_file(str(value)):
                    raise ConfigError(f"{flag}: {value!r} is not a registered controller "
                                      f"(choose from {', '.join(names)}, or evolved:PATH, "
                                      "sb3:PATH for a file)")
                check_controller(str(value), flag)
            try:
                base.with_overrides({axis.field: value})
            except ConfigError as err:
                msg = str(err).removeprefix("flags: ")
                raise ConfigError(f"{flag}={value_text(value)}: {msg}") from None
    if (not any(a.field == "controller.name" for a in axes)
            and base.controller.name not in names
            and not names_a_file(base.controller.name)):
        raise ConfigError(f"controller.name: {base.controller.name!r} is not a registered "
                          f"controller (choose from {', '.join(names)})")


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._=+-]", "-", text)


@dataclass(frozen=True)
class ExperimentSpec:
    """A base config (TOML), grid axes, trials per cell, the first seed, the report kind
    (one of ``REPORTS``) that its store is written up with, where the robots start (one of
    ``placement.PLACEMENTS``) and whether every trial tallies damage."""

    base_toml: str
    axes: tuple[Axis, ...]
    trials: int
    seed_base: int = 0
    report: str = "paper"
    placement: str = "random"
    damage: bool = False

    @property
    def base(self) -> Config:
        return Config.from_toml(self.base_toml, source="base config")

    @property
    def group_names(self) -> list[str]:
        """Columns identifying a cell: controller, robots, then the other grid fields."""
        return ["controller", "robots", *(a.name for a in self.axes if a.name not in ALIASES)]

    def tasks(self) -> list[Task]:
        """Every trial, cell by cell (grid order), seeds innermost."""
        base = self.base
        out = []
        for combo in itertools.product(*(a.values for a in self.axes)):
            overrides = {a.field: v for a, v in zip(self.axes, combo, strict=True)}
            cell = base.with_overrides(overrides) if overrides else base
            params: dict[str, Any] = {"controller": cell.controller.name,
                                      "robots": cell.robots.count}
            params.update({a.name: v for a, v in zip(self.axes, combo, strict=True)
                           if a.name not in ALIASES})
            stem = f"{params['controller']}_r{params['robots']}" + "".join(
                f"_{k}={value_text(v)}" for k, v in params.items() if k not in ALIASES)
            for i in range(self.trials):
                seed = self.seed_base + i
                config = placed(cell.with_overrides({"experiment.seed": seed}), seed,
                                self.placement)
                out.append(Task(key=_slug(f"{stem}_s{seed}"), params=tuple(params.items()),
                                seed=seed, config_toml=config.to_toml(), damage=self.damage))
        return out

    def manifest(self) -> dict[str, Any]:
        """What identifies this experiment in a store folder (no times, no hosts). The
        ``report`` kind, ``placement`` and ``damage`` are written only when they leave their
        defaults, so the manifests of reproduce and sweep stores are what they were before
        comparisons and the stability benchmark joined the engine."""
        data: dict[str, Any] = {
            "format": MANIFEST_FORMAT,
            "base_config": self.base_toml,
            "grid": [{"field": a.field, "values": list(a.values)} for a in self.axes],
            "trials": self.trials, "seed_base": self.seed_base,
            "group_names": self.group_names,
            "tasks": [t.key for t in self.tasks()]}
        if self.report != "paper":
            data["report"] = self.report
        if self.placement != "random":
            data["placement"] = self.placement
        if self.damage:
            data["damage"] = True
        return data

    @classmethod
    def from_manifest(cls, data: dict[str, Any]) -> ExperimentSpec:
        report = str(data.get("report", "paper"))
        if report not in REPORTS:
            raise ValueError(f"report is {report!r}, not one of {', '.join(REPORTS)}")
        placement = str(data.get("placement", "random"))
        if placement not in PLACEMENTS:
            raise ValueError(f"placement is {placement!r}, not one of {', '.join(PLACEMENTS)}")
        damage = data.get("damage", False)
        if not isinstance(damage, bool):
            raise ValueError(f"damage is {damage!r}, not true or false")
        return cls(base_toml=data["base_config"],
                   axes=tuple(Axis(g["field"], tuple(g["values"])) for g in data["grid"]),
                   trials=int(data["trials"]), seed_base=int(data["seed_base"]),
                   report=report, placement=placement, damage=damage)
