"""Same-run speed of two checkouts: full SEEKER steps per second of each, alternated in
rounds, with the Enki peer timed in the same rounds; medians and the ratios.

A checkout is a source folder (``.../src``) of patchsort, e.g. an older commit in a git
worktree; each trial runs in a new process with that folder first on ``PYTHONPATH``, using
this interpreter's packages. The README's before/after figure of 2026-12-22:

    git worktree add ../base 0040dd4
    python studies/speed_ab.py ../base/src src --rounds 5 --steps 2000
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
from pathlib import Path

from patchsort.bench.peer import find_peer, run_peer

TRIAL = """
import time
from patchsort import Config, Simulation
sim = Simulation(Config.paper(), seed=1); sim.step(20)
t0 = time.perf_counter(); sim.step({steps}); print({steps} / (time.perf_counter() - t0))
"""


def trial_rate(src: Path, steps: int) -> float:
    """Steps per second of a SEEKER trial with patchsort imported from ``src``."""
    env = dict(os.environ, PYTHONPATH=str(src))
    out = subprocess.run([sys.executable, "-c", TRIAL.format(steps=steps)], env=env,
                         capture_output=True, text=True, check=True)
    return float(out.stdout.split()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("a", type=Path, help="source folder of checkout A (the reference)")
    ap.add_argument("b", type=Path, help="source folder of checkout B")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--steps", type=int, default=2000)
    args = ap.parse_args()
    for name in ("a", "b"):
        if not (getattr(args, name) / "patchsort" / "__init__.py").is_file():
            ap.error(f"{name}: {getattr(args, name)} holds no patchsort/ package")
    if args.rounds < 1 or args.steps < 1:
        ap.error("--rounds and --steps must be at least 1")
    peer = find_peer()
    rates: dict[str, list[float]] = {"A": [], "B": [], "Enki": []}
    for _ in range(args.rounds):
        rates["A"].append(trial_rate(args.a, args.steps))
        rates["B"].append(trial_rate(args.b, args.steps))
        if not isinstance(peer, str):
            rates["Enki"].append(run_peer(peer, 3, 20000))
    med = {k: statistics.median(v) for k, v in rates.items() if v}
    for k, v in rates.items():
        if v:
            print(f"{k:5s} median {med[k]:7.0f} steps/s  ({min(v):.0f}-{max(v):.0f})")
    print(f"B / A {med['B'] / med['A']:.2f}")
    if "Enki" in med:
        print(f"A / Enki {med['A'] / med['Enki']:.2f}   B / Enki {med['B'] / med['Enki']:.2f}")
    else:
        print(f"Enki peer: not measured ({peer})")


if __name__ == "__main__":
    main()
