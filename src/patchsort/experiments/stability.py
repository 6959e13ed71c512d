"""The stability benchmark as an experiment: does a sorted table stay sorted, and which
behaviour unsorts it?

Every trial starts from a layout (default: the shipped ``sorted`` one, 100 % complete) and
runs ``steps`` control steps of one controller, robots placed clear of the pucks
(``experiments.placement``). ``StabilityPlan.spec`` makes it an ``ExperimentSpec`` of the
same engine as ``reproduce``, ``sweep`` and ``compare``: a grid over the controllers, one
trial per seed, run into a resumable store on a pool or a Dask cluster, each trial also
tallying its damage (``TrialResult.damage``, from ``experiments.damage``). From the stored
trials alone ``summarise`` gives what the benchmark reports: the completion at the end
(mean, min and max over seeds) and, per behaviour kind, how many episodes ran and how many
took a puck out of a cluster. ``reports.stability`` writes it up.

    patchsort bench --stability --seeds 10 --steps 4000 --out results/stability
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from patchsort.config import Config
from patchsort.experiments.damage import KindTally
from patchsort.experiments.grid import Axis, ExperimentSpec
from patchsort.experiments.placement import spawn_near_pucks
from patchsort.experiments.store import StoredTrial, flatten
from patchsort.layouts import layout_overrides, load_layout, shipped_layouts

#: config fields the plan's own knobs set (the rest of its base are ``sets``)
OWN_PREFIXES = ("layout.", "robots.count", "experiment.", "controller.name")


@dataclass(frozen=True)
class StabilityPlan:
    """What to run: controllers x seeds ``seed_base`` ... ``seed_base + seeds - 1``, each
    ``steps`` steps from ``layout`` with ``robots`` robots placed by ``placement``, and any
    other config fields in ``sets``."""

    controllers: tuple[str, ...] = ("seeker", "proximal")
    seeds: int = 10
    steps: int = 4000
    robots: int = 3
    layout: str = "sorted"
    placement: str = "clear"
    sets: dict[str, Any] = field(default_factory=dict)
    seed_base: int = 0

    def base(self) -> Config:
        """The validated config every controller's trials start from (robots not placed)."""
        overrides = {**layout_overrides(self.layout), "robots.count": self.robots,
                     "experiment.steps": self.steps, **self.sets}
        return Config.paper().with_overrides(overrides)

    def spec(self) -> ExperimentSpec:
        """The benchmark as an experiment of the engine, written up as ``stability``."""
        return ExperimentSpec(base_toml=self.base().to_toml(),
                              axes=(Axis("controller.name", tuple(self.controllers)),),
                              trials=self.seeds, seed_base=self.seed_base,
                              report="stability", placement=self.placement, damage=True)


@dataclass(frozen=True)
class SeedResult:
    """One stored trial as the benchmark reads it: completion at the start and the end,
    per-kind damage, and how many robots the simulator's own placement would have put
    within reach of a puck."""

    controller: str
    seed: int
    start_completion: float
    completion: float
    damage: dict[str, KindTally]
    spawn_near_pucks: int


def seed_results(spec: ExperimentSpec, trials: Sequence[StoredTrial]) -> list[SeedResult]:
    """The benchmark's numbers of each stored trial (in store order: controller, seed)."""
    cell = {c: spec.base.with_overrides({"controller.name": c}) for c in controllers(spec)}
    out = []
    for t in trials:
        r = t.result
        k = r.columns.index("completion") - 1  # a layout's metrics start after ``step``
        c = str(t.params["controller"])
        out.append(SeedResult(c, r.seed, r.layouts[0].metrics[k], r.layouts[-1].metrics[k],
                              dict(r.damage or {}), spawn_near_pucks(cell[c], r.seed)))
    return out


def controllers(spec: ExperimentSpec) -> tuple[str, ...]:
    """The spec's controllers, in grid order."""
    axis = next(a for a in spec.axes if a.field == "controller.name")
    return tuple(str(v) for v in axis.values)


def layout_name(config: Config) -> str:
    """The shipped layout whose pucks and robots ``config`` starts from, else "given"."""
    for name in shipped_layouts():
        lay = load_layout(name)
        if (lay.pucks, lay.robots) == (config.layout.pucks, config.layout.robots):
            return name
    return "given"


def departures(config: Config) -> dict[str, Any]:
    """The fields where ``config`` leaves the paper's, but for those the plan sets itself
    (layout, robots, steps, controller): what ``--set`` changed."""
    paper = flatten(Config.paper().model_dump(mode="json"))
    mine = flatten(config.model_dump(mode="json"))
    return {k: v for k, v in mine.items()
            if paper.get(k) != v and not k.startswith(OWN_PREFIXES)}


def summarise(spec: ExperimentSpec, trials: Sequence[StoredTrial]) -> dict[str, Any]:
    """The benchmark's JSON document from the stored trials: the plan (read back from the
    spec), and per controller the completion statistics and the damage tallies."""
    base = spec.base
    rows_all = seed_results(spec, trials)
    out: dict[str, Any] = {
        "plan": {"controllers": list(controllers(spec)), "seeds": spec.trials,
                 "seed_base": spec.seed_base, "steps": base.experiment.steps,
                 "robots": base.robots.count, "layout": layout_name(base),
                 "placement": spec.placement, "sets": departures(base)},
        "trials_stored": len(trials), "trials_total": len(spec.tasks()), "controllers": {}}
    for c in controllers(spec):
        rows = [r for r in rows_all if r.controller == c]
        if not rows:
            continue
        ends = [r.completion for r in rows]
        total: dict[str, KindTally] = {}
        for r in rows:
            for kind, t in r.damage.items():
                total.setdefault(kind, KindTally()).add(t)
        out["controllers"][c] = {
            "completion": {"mean": float(np.mean(ends)), "min": min(ends), "max": max(ends),
                           "per_seed": ends},
            "start_completion": [r.start_completion for r in rows],
            "spawn_near_pucks": [r.spawn_near_pucks for r in rows],
            "damage": {k: t.to_json() for k, t in total.items()},
            "damage_per_seed": [{k: t.to_json() for k, t in r.damage.items()} for r in rows],
        }
    return out


def summary_json_text(summary: dict[str, Any]) -> str:
    """``stability.json``: the summary as indented JSON."""
    return json.dumps(summary, indent=1) + "\n"
