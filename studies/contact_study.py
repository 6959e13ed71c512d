"""Contact study: which Chipmunk settings keep pushed pucks from overlapping, in fewest steps.

The authors step JBox2D once per physics step with 100 position iterations
(``world.step(1/14f, 3, 100)`` in RunOffline.java), so pushed pucks barely overlap. Chipmunk
corrects overlap with bias velocities instead: ``collision_bias`` (the overlap left after
one second), ``collision_slop`` (overlap allowed), ``iterations`` and the number of Chipmunk
steps per physics step (``engine_substeps``). This script runs the same crowded trials
(5 SEEKER robots, 30 pucks; and the sorted layout, where robots push into clusters) under
each setting and reports puck-puck and puck-rim overlap (max and 99.9th percentile over
every step) and the physics cost, so the default can be the cheapest setting whose
overlap is no worse than the previous default's (2 substeps, Chipmunk's bias and slop,
the damping split evenly: 0.58 / 0.45 cm puck-puck, max / 99.9th percentile, in the crowded
scene; 0.50 / 0.44 from the sorted start).

    python studies/contact_study.py [--steps 3000] [--seeds 2] [--only TEXT] [--out FILE.md]
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from patchsort import Config, Simulation
from patchsort.experiments.placement import placed
from patchsort.layouts import layout_overrides
from patchsort.simulation import SectionClock
from patchsort.world.arena import wall_distance

#: name -> physics overrides; "reference" is the previous default
CHIPMUNK = {"physics.collision_bias": (1.0 - 0.1) ** 60, "physics.collision_slop": 0.1,
            "physics.broadphase": "tree"}
HASH = {"physics.broadphase": "hash", "physics.hash_cell": 10.0, "physics.hash_cells": 500}
SETTINGS: dict[str, dict[str, float]] = {
    "1 substep, Chipmunk's bias and slop": {"physics.engine_substeps": 1, **CHIPMUNK},
    "1 substep, bias 1e-4, slop 0.05": {
        "physics.engine_substeps": 1, "physics.collision_bias": 1e-4,
        "physics.collision_slop": 0.05},
    "1 substep, bias 1e-4, slop 0.05, 20 iterations": {
        "physics.engine_substeps": 1, "physics.collision_bias": 1e-4,
        "physics.collision_slop": 0.05, "physics.iterations": 20},
    "2 substeps, Chipmunk's bias and slop, tree (the default before 2026-12-22)": {
        "physics.engine_substeps": 2, **CHIPMUNK},
    "2 substeps, bias 1e-4, slop 0.05": {
        "physics.engine_substeps": 2, "physics.collision_bias": 1e-4,
        "physics.collision_slop": 0.05},
    "3 substeps, Chipmunk's bias and slop": {"physics.engine_substeps": 3, **CHIPMUNK},
    "2 substeps, spatial hash of 10 cm cells (the default)": {
        "physics.engine_substeps": 2, **CHIPMUNK, **HASH},
    "2 substeps, spatial hash of 15 cm cells": {
        "physics.engine_substeps": 2, **CHIPMUNK, **HASH, "physics.hash_cell": 15.0},
    "2 substeps, spatial hash of 5 cm cells": {
        "physics.engine_substeps": 2, **CHIPMUNK, **HASH, "physics.hash_cell": 5.0},
    "2 substeps, spatial hash of 20 cm cells": {
        "physics.engine_substeps": 2, **CHIPMUNK, **HASH, "physics.hash_cell": 20.0},
    "2 substeps, spatial hash of 10 cm cells, 2000 in the table": {
        "physics.engine_substeps": 2, **CHIPMUNK, **HASH, "physics.hash_cells": 2000},
    "2 substeps, spatial hash of 10 cm cells, 5 iterations": {
        "physics.engine_substeps": 2, **CHIPMUNK, **HASH, "physics.iterations": 5},
    "1 substep, spatial hash of 10 cm cells": {
        "physics.engine_substeps": 1, **CHIPMUNK, **HASH},
}

SCENES: dict[str, dict[str, object]] = {
    "5 robots, random start": {"robots.count": 5},
    "3 robots, sorted start": {"robots.count": 3},
}


def overlaps(sim: Simulation) -> tuple[float, float]:
    """Largest puck-puck and puck-rim overlap of the current state, cm (0 if none)."""
    st, cfg = sim.state(), sim.config
    r = cfg.pucks.radius
    d = np.hypot(*(st.puck_xy[:, None] - st.puck_xy[None]).transpose(2, 0, 1))
    np.fill_diagonal(d, np.inf)
    rim = wall_distance(cfg.table, st.puck_xy[:, 0], st.puck_xy[:, 1])
    return max(0.0, 2 * r - float(d.min())), max(0.0, r - float(rim.min()))


def run(name: str, scene: str, seed: int, steps: int) -> tuple[str, str, list[float],
                                                               list[float], float]:
    """One trial of one setting: per-step overlaps and the physics time per control step."""
    over: dict[str, object] = {**SETTINGS[name], **SCENES[scene]}
    config = Config.paper().with_overrides(over)
    if "sorted" in scene:
        sorted_start = config.with_overrides({**layout_overrides("sorted"),
                                              "experiment.seed": seed})
        config = placed(sorted_start, seed, "clear")
    sim = Simulation(config, seed=seed)
    sim.clock = SectionClock()  # the physics time of the trial's own steps
    pp, pw = [], []
    for _ in range(steps):
        sim.step(1)
        a, b = overlaps(sim)
        pp.append(a)
        pw.append(b)
    physics = sim.clock.totals["physics"] / steps
    return name, scene, pp, pw, physics


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default=None)
    ap.add_argument("--only", action="append", default=None, metavar="TEXT",
                    help="run only the settings whose name contains TEXT (repeatable)")
    a = ap.parse_args()
    names = [n for n in SETTINGS if a.only is None or any(t in n for t in a.only)]
    if not names:
        ap.error(f"--only: no setting matches {a.only}; settings: {', '.join(SETTINGS)}")
    jobs = [(n, s, seed, a.steps) for n in names for s in SCENES for seed in range(a.seeds)]
    results: dict[tuple[str, str], list[tuple[list[float], list[float], float]]] = {}
    with ProcessPoolExecutor(a.workers) as pool:
        for name, scene, pp, pw, cost in pool.map(run, *zip(*jobs, strict=True)):
            results.setdefault((name, scene), []).append((pp, pw, cost))
    lines = [f"Contact study: {a.steps} control steps x {a.seeds} seeds per scene; overlap "
             "in cm (max / 99.9th percentile over every step); physics time per control "
             "step (3 physics steps) over the trial's own steps, median of the seeds, us, "
             + ("one trial at a time." if a.workers == 1 else
                f"{a.workers} trials at a time (timings shared the cores)."),
             "", "| setting | scene | puck-puck max | p99.9 | puck-rim max | p99.9 | physics us |",
             "|---|---|---|---|---|---|---|"]
    for (name, scene), runs in results.items():
        pp = np.concatenate([r[0] for r in runs])
        pw = np.concatenate([r[1] for r in runs])
        cost = float(np.median([r[2] for r in runs])) * 1e6
        lines.append(f"| {name} | {scene} | {pp.max():.2f} | {np.percentile(pp, 99.9):.2f} "
                     f"| {pw.max():.2f} | {np.percentile(pw, 99.9):.2f} | {cost:.0f} |")
    text = "\n".join(lines)
    print(text)
    if a.out:
        with open(a.out, "w") as fh:
            fh.write(text + "\n")


if __name__ == "__main__":
    main()
