"""The stability benchmark: does a sorted table stay sorted, and which behaviour unsorts it?

Every trial starts from a layout (default: the shipped ``sorted`` one, 100 % complete) and
runs ``steps`` control steps of one controller; the benchmark reports the completion at the
end (mean, min and max over seeds) and, from ``patchsort.damage``, per behaviour kind how
many episodes ran and how many took a puck out of a cluster. Seeds run in a process pool;
each trial is a pure function of its config and seed, so results do not depend on workers.

Robots are placed clear of the pucks by default (``placement="clear"``: seeded rejection
sampling, every robot's circumscribed circle at least ``CLEARANCE`` cm from every puck),
because the simulator's own placement ignores pucks and may start a robot on a cluster,
which would count a spawn overlap as damage. ``placement="random"`` uses the simulator's.

    python benchmarks/stability.py --seeds 10 --steps 4000 --controllers seeker,proximal
    patchsort bench --stability --seeds 10 --steps 4000
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing as mp
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from patchsort.camera.threads import one_thread_per_trial
from patchsort.config import Config, ConfigError, parse_sets
from patchsort.damage import KindTally, tally
from patchsort.experiments.flags import name_list, whole
from patchsort.layouts import layout_overrides
from patchsort.metrics import sorting_metrics
from patchsort.world.arena import wall_distance
from patchsort.world.bodies import RobotGeometry

#: gap (cm) between a clear-placed robot's circumscribed circle and the nearest puck
CLEARANCE = 2.0
PLACEMENTS = ("clear", "random")


@dataclass(frozen=True)
class StabilityPlan:
    """What to run: controllers x seeds 0..seeds-1, each ``steps`` steps from ``layout``."""

    controllers: tuple[str, ...] = ("seeker", "proximal")
    seeds: int = 10
    steps: int = 4000
    robots: int = 3
    layout: str = "sorted"
    placement: str = "clear"
    sets: dict[str, Any] = field(default_factory=dict)

    def config(self, controller: str) -> Config:
        """The validated config of ``controller``'s trials (robots not yet placed)."""
        overrides = {**layout_overrides(self.layout), "robots.count": self.robots,
                     "controller.name": controller, "experiment.steps": self.steps,
                     **self.sets}
        return Config.paper().with_overrides(overrides)


@dataclass(frozen=True)
class SeedResult:
    """One trial: completion at the start and the end, per-kind damage, and how many robots
    the simulator's own placement would have put within reach of a puck."""

    controller: str
    seed: int
    start_completion: float
    completion: float
    damage: dict[str, KindTally]
    spawn_near_pucks: int


# ---- robot placement -----------------------------------------------------------------------
def _puck_xy(config: Config) -> np.ndarray:
    pucks = config.layout.pucks or []
    return np.array([[x, y] for x, y, _ in pucks], dtype=float).reshape(-1, 2)


def near_pucks(config: Config, robot_xy: np.ndarray, clearance: float = 0.0) -> int:
    """How many robots' circumscribed circles come within ``clearance`` of a layout puck."""
    pucks = _puck_xy(config)
    if len(pucks) == 0 or len(robot_xy) == 0:
        return 0
    reach = RobotGeometry.from_config(config).extent + config.pucks.radius + clearance
    d = np.hypot(*(robot_xy[:, None, :] - pucks[None, :, :]).transpose(2, 0, 1))
    return int((d.min(axis=1) < reach).sum())


def clear_robot_poses(config: Config, seed: int, clearance: float = CLEARANCE,
                      tries: int = 20000) -> list[tuple[float, float, float]]:
    """Seeded robot poses (x, y, heading in degrees) with the whole robot inside the rim, at
    least two robot lengths apart (as the simulator's placement) and clear of every puck."""
    rng = np.random.default_rng([seed, 0x57AB1E])
    geom = RobotGeometry.from_config(config)
    # two robot lengths, hull and gripper (as ``place_robots``)
    t, min_robot = config.table, 2.0 * geom.overall_length
    poses: list[tuple[float, float, float]] = []
    for _ in range(tries):
        if len(poses) == config.robots.count:
            break
        x, y = rng.uniform(-t.size_x / 2, t.size_x / 2), rng.uniform(-t.size_y / 2, t.size_y / 2)
        if (float(wall_distance(t, x, y)) >= geom.extent
                and near_pucks(config, np.array([[x, y]]), clearance) == 0
                and all(math.hypot(x - a, y - b) >= min_robot for a, b, _ in poses)):
            poses.append((float(x), float(y), float(rng.uniform(-180.0, 180.0))))
    if len(poses) < config.robots.count:
        raise ConfigError(f"--robot-placement: cannot place {config.robots.count} robots "
                          "clear of the layout's pucks; use --robot-placement random")
    return poses


def trial_config(config: Config, seed: int, placement: str) -> Config:
    """``config`` for ``seed``, robots placed clear of the pucks unless the layout gives
    robots or ``placement`` is "random"."""
    config = config.with_overrides({"experiment.seed": seed})
    if placement == "clear" and config.layout.robots is None:
        config = config.with_overrides({"layout.robots": clear_robot_poses(config, seed)})
    return config


# ---- one trial -----------------------------------------------------------------------------
def run_seed(config: Config, controller: str, seed: int, placement: str) -> SeedResult:
    """Run one trial with a ``DamageTracker`` attached; pure in (config, seed, placement)."""
    from patchsort.damage import DamageTracker
    from patchsort.simulation import Simulation

    sim = Simulation(trial_config(config, seed, placement), seed)
    tracker = DamageTracker(sim)
    sim.observers.append(tracker.observe)
    start = _completion(sim)
    sim.step(config.experiment.steps)
    episodes = tracker.finish()
    return SeedResult(controller, seed, start, _completion(sim), tally(episodes),
                      spawn_near_pucks(config, seed))


def spawn_near_pucks(config: Config, seed: int) -> int:
    """Robots that the simulator's own placement for ``seed`` puts within reach of a puck
    (their circumscribed circle touching or overlapping one)."""
    from patchsort.simulation import trial_generators
    from patchsort.world.arena import initial_layout

    pucks, poses, _ = trial_generators(seed, config.robots.count)
    return near_pucks(config, initial_layout(config, pucks, poses).robots[:, :2])


def _completion(sim: Any) -> float:
    st = sim.state()
    return float(sorting_metrics(st.puck_xy, st.puck_colour, sim.config).completion)




def run_plan(plan: StabilityPlan, workers: int = 1,
             progress: Callable[[SeedResult, float], None] | None = None) -> list[SeedResult]:
    """All trials of the plan, ordered by controller (plan order) then seed."""
    configs = {c: plan.config(c) for c in plan.controllers}  # bad input fails before running
    jobs = [(configs[c], c, s, plan.placement) for c in plan.controllers
            for s in range(plan.seeds)]
    t0 = time.perf_counter()
    results: list[SeedResult] = []
    if workers <= 1:
        for job in jobs:
            results.append(run_seed(*job))
            if progress:
                progress(results[-1], time.perf_counter() - t0)
    else:
        with ProcessPoolExecutor(max_workers=min(workers, len(jobs)),
                                 initializer=one_thread_per_trial,
                                 mp_context=mp.get_context("spawn")) as pool:
            for fut in as_completed([pool.submit(run_seed, *job) for job in jobs]):
                results.append(fut.result())
                if progress:
                    progress(results[-1], time.perf_counter() - t0)
    order = {c: i for i, c in enumerate(plan.controllers)}
    return sorted(results, key=lambda r: (order[r.controller], r.seed))


# ---- summary, tables and JSON --------------------------------------------------------------
def summarise(plan: StabilityPlan, results: Sequence[SeedResult]) -> dict[str, Any]:
    """The JSON document: the plan, and per controller completion stats and damage."""
    out: dict[str, Any] = {"plan": asdict(plan), "revision": source_revision(),
                           "controllers": {}}
    for c in plan.controllers:
        rows = [r for r in results if r.controller == c]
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


def format_tables(summary: dict[str, Any]) -> str:
    """The completion table and the damage table, as Markdown."""
    plan = summary["plan"]
    n = plan["seeds"]
    lines = [f"stability from the {plan['layout']} layout: {plan['robots']} robots, "
             f"{plan['steps']:,} steps, seeds 0-{n - 1}, robots placed {plan['placement']}"
             + (f", --set {plan['sets']}" if plan["sets"] else ""), "",
             f"| controller | completion at step {plan['steps']:,}: mean | min | max | "
             "start (mean) | seeds where random placement puts a robot by a puck |",
             "|---|---|---|---|---|---|"]
    for c, s in summary["controllers"].items():
        comp = s["completion"]
        near = sum(1 for k in s["spawn_near_pucks"] if k)
        lines.append(f"| {c} | {comp['mean']:.1f} % | {comp['min']:.1f} % | "
                     f"{comp['max']:.1f} % | {np.mean(s['start_completion']):.1f} % | "
                     f"{near} of {n} |")
    lines += ["", "episodes that end holding a puck which, at their start, the robot did not "
              "hold and which sat in a cluster of >= 2", "",
              "| controller | episode | episodes | mean steps | took a cluster puck | share "
              "| pucks taken |", "|---|---|---|---|---|---|---|"]
    for c, s in summary["controllers"].items():
        for kind, t in s["damage"].items():
            mean = t["steps"] / t["episodes"] if t["episodes"] else 0.0
            lines.append(f"| {c} | {kind} | {t['episodes']:,} | {mean:.1f} | {t['took']:,} | "
                         f"{100 * t['share']:.1f} % | {t['pucks']:,} |")
    return "\n".join(lines)


def source_revision() -> str | None:
    """``git log -1 --oneline`` of the source tree (with "+ local changes" if dirty), or None."""
    root = Path(__file__).resolve().parents[2]
    try:
        head = subprocess.run(["git", "-C", str(root), "log", "-1", "--oneline"],
                              capture_output=True, text=True, timeout=10, check=True)
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain",
                                "--untracked-files=no"], capture_output=True, text=True,
                               timeout=10, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return head.stdout.strip() + (" + local changes" if dirty.stdout.strip() else "")


# ---- command line --------------------------------------------------------------------------
def add_arguments(p: argparse.ArgumentParser | argparse._ArgumentGroup, *,
                  steps: bool = True) -> None:
    """The benchmark's flags (read as text, checked by ``plan_from_args``)."""
    p.add_argument("--seeds", metavar="N", help="seeds 0..N-1 per controller (default 10)")
    if steps:
        p.add_argument("--steps", metavar="N", help="control steps per trial (default 4000)")
    p.add_argument("--robots", metavar="N", help="robots per trial (default 3)")
    p.add_argument("--controllers", metavar="A,B", help="default seeker,proximal")
    p.add_argument("--layout", metavar="NAME|FILE", help="starting layout (default sorted)")
    p.add_argument("--robot-placement", metavar="HOW", help="clear (default: seeded, clear "
                   "of the pucks) or random (the simulator's, which ignores pucks)")
    p.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                   help="override any config field (repeatable)")
    p.add_argument("--workers", metavar="N", help="worker processes (default: all cores)")
    p.add_argument("--out", metavar="FILE.json", help="also write the results as JSON")


def plan_from_args(args: argparse.Namespace) -> tuple[StabilityPlan, int]:
    """(checked plan, workers) from the flags; bad values raise ``ConfigError``."""
    from patchsort.control.registry import controller_names
    from patchsort.experiments.runner import default_workers

    controllers = name_list(args.controllers, "--controllers") or ("seeker", "proximal")
    known = controller_names()
    for c in controllers:
        if c not in known:
            raise ConfigError(f"--controllers: {c!r} is not a registered controller "
                              f"(choose from {', '.join(known)})")
    placement = (args.robot_placement or "clear").strip()
    if placement not in PLACEMENTS:
        raise ConfigError(f"--robot-placement: must be clear or random (got {placement!r})")
    plan = StabilityPlan(
        controllers=controllers, seeds=whole(args.seeds, "--seeds") or 10,
        steps=whole(getattr(args, "steps", None), "--steps") or 4000,
        robots=whole(args.robots, "--robots", 1, 64) or 3, layout=args.layout or "sorted",
        placement=placement, sets=parse_sets(args.set))
    plan.config(controllers[0])  # the layout and --set fields are checked now
    return plan, whole(args.workers, "--workers", 1, 1024) or default_workers()


def run_from_args(args: argparse.Namespace) -> int:
    """Run the benchmark the flags describe; print the tables; write ``--out`` JSON."""
    plan, workers = plan_from_args(args)
    out = Path(args.out) if args.out else None
    if out is not None and out.is_dir():
        raise ConfigError(f"--out: {out} is a folder; give a file name such as stability.json")

    def report(r: SeedResult, elapsed: float) -> None:
        print(f"{r.controller} seed {r.seed}: {r.completion:.1f} % ({elapsed:.0f} s)",
              file=sys.stderr, flush=True)

    t0 = time.perf_counter()
    summary = summarise(plan, run_plan(plan, workers, report))
    summary["seconds"] = round(time.perf_counter() - t0, 1)
    summary["workers"] = workers
    print(format_tables(summary))
    print(f"\n({summary['seconds']:.0f} s on {workers} workers; measured on "
          f"{summary['revision'] or 'an unknown revision'})")
    if out is not None:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(summary, indent=1) + "\n")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``python benchmarks/stability.py``: one line and exit status 2 on bad input."""
    parser = argparse.ArgumentParser(prog="stability", description=__doc__.split("\n\n")[0])
    add_arguments(parser)
    args = parser.parse_args(argv)
    try:
        return run_from_args(args)
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
