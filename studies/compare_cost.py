"""What a comparison costs, from a store's ``run.log``, and what a bigger one would cost.

``run.log`` has one line per trial with its wall time and the worker process's CPU time
(``trial KEY 12.34s (cpu 11.20s) on HOST``). This script groups them by controller and
robot count, prints CPU seconds per 1,000 control steps, and extrapolates to a comparison of
``--controllers`` controllers x the store's robot counts x ``--seeds`` seeds x ``--steps``
steps on ``--cores`` cores: the total CPU time over the cores, which is the wall time of an
idle machine if the pool keeps every core busy (longest trials first). Controllers that the
store does not hold are costed like the mean of its camera controllers (every controller
but ``wander`` looks through the camera); that is an assumption, and the output says so.

A short trial's CPU time holds a fixed part (building the simulation and its camera tables,
loading the compiled kernels in a fresh worker) that a long one spreads thin. With
``--shorter STORE2`` (the same cells run for fewer steps) each cell's cost is fitted as
``fixed + per_step x steps`` through the two stores' means, and that line is extrapolated
instead of the longer store's cost per step.

    python studies/compare_cost.py /tmp/compare_measure6k --shorter /tmp/compare_measure \\
        --controllers 6 --seeds 10 --steps 20000 --cores 2
"""

from __future__ import annotations

import argparse
import json
import re
import statistics
import tomllib
from collections import defaultdict
from pathlib import Path

LINE = re.compile(r"^trial (\S+) ([\d.]+)s \(cpu ([\d.]+)s\) on ")
RAN = re.compile(r"^ran (\d+) trials in ([\d.]+)s on (.+)$")


def read_store(store: Path) -> tuple[int, dict[tuple[str, int], list[float]],
                                     dict[tuple[str, int], list[float]], list[tuple]]:
    """Steps per trial, wall and CPU seconds per (controller, robots), and the run lines."""
    manifest = json.loads((store / "experiment.json").read_text())
    steps = tomllib.loads(manifest["base_config"])["experiment"]["steps"]
    wall: dict[tuple[str, int], list[float]] = defaultdict(list)
    cpu: dict[tuple[str, int], list[float]] = defaultdict(list)
    runs = []
    for line in (store / "run.log").read_text().splitlines():
        if m := LINE.match(line):
            ctrl, r = m.group(1).split("_")[:2]
            wall[(ctrl, int(r[1:]))].append(float(m.group(2)))
            cpu[(ctrl, int(r[1:]))].append(float(m.group(3)))
        elif m := RAN.match(line):
            runs.append((int(m.group(1)), float(m.group(2)), m.group(3)))
    return steps, wall, cpu, runs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("store", type=Path)
    ap.add_argument("--shorter", type=Path, help="the same cells run for fewer steps")
    ap.add_argument("--controllers", type=int, default=6)
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--steps", type=int, default=20_000)
    ap.add_argument("--cores", type=int, default=2)
    args = ap.parse_args()
    steps, wall, cpu, runs = read_store(args.store)
    controllers = sorted({c for c, _ in cpu})
    robots = sorted({r for _, r in cpu})
    print(f"store: {args.store} ({steps} steps per trial)")
    print("CPU seconds per 1000 steps (mean over trials), wall/CPU in brackets")
    print("controller " + "".join(f"{r:>14} robots" for r in robots))
    per_k: dict[tuple[str, int], float] = {}
    for c in controllers:
        cells = []
        for r in robots:
            per_k[(c, r)] = statistics.mean(cpu[(c, r)]) / steps * 1000
            ratio = sum(wall[(c, r)]) / sum(cpu[(c, r)])
            cells.append(f"{per_k[(c, r)]:>10.2f} [{ratio:.1f}x]")
        print(f"{c:<10} " + "".join(f"{x:>21}" for x in cells))
    for n, seconds, where in runs:
        total_cpu = sum(sum(v) for v in cpu.values())
        print(f"run: {n} trials in {seconds:.0f} s wall on {where}; CPU of the trials "
              f"{total_cpu:.0f} s ({total_cpu / seconds:.2f} cores busy on average)")
    # a trial's CPU seconds at the target length, per cell: the longer store's cost per
    # step, or the line through both stores
    at_target = {k: v * args.steps / 1000 for k, v in per_k.items()}
    if args.shorter is not None:
        short_steps, _, short_cpu, _ = read_store(args.shorter)
        print(f"fit through {args.shorter} ({short_steps} steps): fixed CPU s + CPU s per "
              "1000 steps")
        for c in controllers:
            fits = []
            for r in robots:
                long_mean = statistics.mean(cpu[(c, r)])
                short_mean = statistics.mean(short_cpu[(c, r)])
                per_step = (long_mean - short_mean) / (steps - short_steps)
                fixed = long_mean - per_step * steps
                at_target[(c, r)] = fixed + per_step * args.steps
                fits.append(f"{fixed:>6.2f} + {per_step * 1000:.2f}")
            print(f"{c:<10} " + "".join(f"{x:>21}" for x in fits))
    camera = [c for c in controllers if c != "wander"] or controllers
    missing = max(args.controllers - len(controllers), 0)
    per_r = {r: sum(at_target[(c, r)] for c in controllers)
             + missing * statistics.mean(at_target[(c, r)] for c in camera) for r in robots}
    total = sum(per_r.values()) * args.seeds
    longest = max(at_target.values())
    print(f"one trial of {args.steps} steps: {min(at_target.values()):.0f} to {longest:.0f} "
          "CPU s")
    print(f"extrapolated: {args.controllers} controllers ({missing} costed like the mean of "
          f"{', '.join(camera)}) x robots {robots} x {args.seeds} seeds x {args.steps} steps "
          f"= {total:.0f} CPU s = {total / args.cores / 60:.1f} min on {args.cores} idle cores")


if __name__ == "__main__":
    main()
