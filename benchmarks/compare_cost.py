"""What a comparison costs, from a store's ``run.log``, and what a bigger one would cost.

``run.log`` has one line per trial with its wall time and the worker process's CPU time
(``trial KEY 12.34s (cpu 11.20s) on HOST``). This script groups them by controller and
robot count, prints CPU seconds per 1,000 control steps, and extrapolates to a comparison of
``--controllers`` controllers x the store's robot counts x ``--seeds`` seeds x ``--steps``
steps on ``--cores`` cores: the total CPU time over the cores, which is the wall time of an
idle machine if the pool keeps every core busy (longest trials first). Controllers that the
store does not hold are costed like the mean of its camera controllers (every controller
but ``wander`` looks through the camera); that is an assumption, and the output says so.

    python benchmarks/compare_cost.py /tmp/compare_measure --controllers 6 --seeds 10 \\
        --steps 20000 --cores 2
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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("store", type=Path)
    ap.add_argument("--controllers", type=int, default=6)
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--steps", type=int, default=20_000)
    ap.add_argument("--cores", type=int, default=2)
    args = ap.parse_args()
    manifest = json.loads((args.store / "experiment.json").read_text())
    steps = tomllib.loads(manifest["base_config"])["experiment"]["steps"]
    wall: dict[tuple[str, int], list[float]] = defaultdict(list)
    cpu: dict[tuple[str, int], list[float]] = defaultdict(list)
    runs = []
    for line in (args.store / "run.log").read_text().splitlines():
        if m := LINE.match(line):
            ctrl, r = m.group(1).split("_")[:2]
            wall[(ctrl, int(r[1:]))].append(float(m.group(2)))
            cpu[(ctrl, int(r[1:]))].append(float(m.group(3)))
        elif m := RAN.match(line):
            runs.append((int(m.group(1)), float(m.group(2)), m.group(3)))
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
    camera = [c for c in controllers if c != "wander"] or controllers
    missing = max(args.controllers - len(controllers), 0)
    per_r = {r: sum(per_k[(c, r)] for c in controllers)
             + missing * statistics.mean(per_k[(c, r)] for c in camera) for r in robots}
    total = sum(per_r.values()) * args.steps / 1000 * args.seeds
    print(f"extrapolated: {args.controllers} controllers ({missing} costed like the mean of "
          f"{', '.join(camera)}) x robots {robots} x {args.seeds} seeds x {args.steps} steps "
          f"= {total:.0f} CPU s = {total / args.cores / 60:.1f} min on {args.cores} idle cores")


if __name__ == "__main__":
    main()
