"""Local-map benchmark: the map kernel's cost per robot frame beside vision's, and VFH+'s.

States are snapshots of a running SEEKER trial (every ``--every`` steps). For each state all
robots' frames are rendered once; then, on those frames, the median of ``--reps``
repetitions of ``--calls`` calls of

- vision: ``Sensor.perceive`` of a sensor without maps (the paper's percepts);
- map kernel: ``build_local_maps`` of the same frames (what ``local_map=True`` adds);
- vision with maps: ``perceive`` of a ``Sensor(config, local_map=True)``;
- VFH+: ``vfh_plus`` toward straight ahead on each frame's map (the controllers' side);
- render: ``Sensor.render`` (for scale).

The figures are medians over states, per robot frame, in microseconds of this process's CPU
time (``time.process_time``, so other work on a shared machine does not inflate them), with
the ratios to vision measured in the same run. Numba runs ``--threads`` threads (default 1,
as a sweep worker does: CPU time then counts no spinning of idle pool threads).

    python benchmarks/bench_localmap.py [--robots 4] [--states 15] [--reps 5] [--calls 20]
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable
from functools import partial

import numba

from patchsort import Config, Simulation
from patchsort.camera.occupancy import build_local_maps
from patchsort.camera.sensor import Sensor
from patchsort.control.vfh import VFHParams, vfh_plus
from patchsort.localmap import LocalMap


def median_time(fn: Callable[[], object], calls: int, reps: int) -> float:
    fn()
    out = []
    for _ in range(reps):
        t = time.process_time()
        for _ in range(calls):
            fn()
        out.append((time.process_time() - t) / calls)
    return statistics.median(out)


def vfh_all(maps: list[LocalMap], params: VFHParams) -> None:
    for m in maps:
        vfh_plus(m, 0.0, params)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=4)
    ap.add_argument("--states", type=int, default=15)
    ap.add_argument("--every", type=int, default=200)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--calls", type=int, default=20)
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args()
    numba.set_num_threads(args.threads)
    config = Config.paper().with_overrides({"robots.count": args.robots,
                                            "controller.name": "seeker"})
    sim = Simulation(config, seed=1)
    plain, mapped = Sensor(config), Sensor(config, local_map=True)
    assert mapped.map_tables is not None
    tables, params = mapped.map_tables, VFHParams.from_config(config)
    figures: dict[str, list[float]] = {k: [] for k in
                                       ("render", "vision", "map kernel",
                                        "vision with maps", "VFH+")}
    for _ in range(args.states):
        sim.step(args.every)
        state = sim.state()
        n = state.n_robots
        plain.render(state)
        mapped.render(state)
        labels = plain.labels.copy()
        maps = build_local_maps(labels, tables)

        timed: dict[str, Callable[[], object]] = {
            "render": partial(plain.render, state), "vision": plain.perceive,
            "map kernel": partial(build_local_maps, labels, tables),
            "vision with maps": mapped.perceive, "VFH+": partial(vfh_all, maps, params)}
        for name, fn in timed.items():
            figures[name].append(1e6 * median_time(fn, args.calls, args.reps) / n)
    med = {k: statistics.median(v) for k, v in figures.items()}
    print(f"local map benchmark: {args.robots} robots, {args.states} states of a SEEKER "
          f"trial, medians of {args.reps} x {args.calls} calls, {args.threads} numba "
          f"thread(s); "
          f"{len(tables.pixel)} mapped pixels, {tables.grid.n_side} x "
          f"{tables.grid.n_forward} cells\n")
    print("| per robot frame | median over states | min - max | vs vision |")
    print("|---|---|---|---|")
    for k, v in figures.items():
        print(f"| {k} | {med[k]:.1f} us | {min(v):.1f} - {max(v):.1f} us | "
              f"{med[k] / med['vision']:.2f}x |")


if __name__ == "__main__":
    main()
