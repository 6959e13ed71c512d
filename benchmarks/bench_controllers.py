"""Control steps per second of a full SEEKER trial, side by side with its ceilings.

Measured in one run, medians over several repetitions:

- ``seeker``: the paper's trial (3 robots, 160 x 120 cameras): physics, rendering, vision
  and the behaviours, as ``patchsort run`` does it;
- ``proximal``: the same without colour_seek;
- ``wander``: the physics-only ceiling through ``Simulation`` (no camera is rendered);
- ``physics``: ``PhysicsWorld`` alone, the same number of physics steps per control step;
- ``enki``: the C++ peer ``../shared/bench/enki_peer.py`` (Enki 2, 60-pixel line cameras) if
  the system Python has ``pyenki`` (``apt-get install -y python3-enki2``).

Usage::

    python benchmarks/bench_controllers.py                 # defaults: 3 robots, 160 x 120
    python benchmarks/bench_controllers.py --steps 2000 --repeats 5 --json bench.json
"""

from __future__ import annotations

import argparse
import json
import re
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from patchsort.config import Config
from patchsort.simulation import Simulation
from patchsort.world.arena import initial_layout
from patchsort.world.physics import PhysicsWorld

ENKI = Path(__file__).resolve().parents[1].parent / "shared" / "bench" / "enki_peer.py"


def trial_config(controller: str, robots: int, width: int, height: int) -> Config:
    return Config.paper().with_overrides({
        "controller.name": controller, "robots.count": robots,
        "camera.width": width, "camera.height": height,
    })


def time_simulation(config: Config, steps: int, seed: int) -> float:
    """Steps per second of ``Simulation.step`` after a short warm-up (kernels compiled)."""
    sim = Simulation(config, seed=seed)
    sim.step(20)
    start = time.perf_counter()
    sim.step(steps)
    return steps / (time.perf_counter() - start)


def time_physics(config: Config, steps: int, seed: int) -> float:
    """Steps per second of the bare physics world driven straight ahead."""
    from patchsort.simulation import trial_generators

    pucks, poses, _ = trial_generators(seed, config.robots.count)
    world = PhysicsWorld(config, initial_layout(config, pucks, poses))
    world.set_drive(np.tile([1.0, 0.0], (config.robots.count, 1)))
    substeps = config.physics.substeps
    start = time.perf_counter()
    for _ in range(steps):
        for _ in range(substeps):
            world.step()
    return steps / (time.perf_counter() - start)


def median_rate(fn: Callable[[int], float], repeats: int) -> tuple[float, list[float]]:
    rates = [fn(seed) for seed in range(repeats)]
    return statistics.median(rates), rates


def time_enki(robots: int, steps: int) -> float | str:
    """The peer's steps per second, or why it could not run."""
    if not ENKI.is_file():
        return f"missing {ENKI}"
    try:
        out = subprocess.run(["/usr/bin/python3", str(ENKI), "--robots", str(robots),
                              "--steps", str(steps)], capture_output=True, text=True,
                             timeout=600, check=False)
    except (OSError, subprocess.TimeoutExpired) as err:
        return f"could not run: {err}"
    match = re.search(r"steps_per_s=([0-9.]+)", out.stdout)
    if not match:
        tail = (out.stderr.strip().splitlines() or ["no output"])[-1]
        return f"failed: {tail} (needs apt-get install -y python3-enki2)"
    return float(match.group(1))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=3)
    ap.add_argument("--width", type=int, default=160)
    ap.add_argument("--height", type=int, default=120)
    ap.add_argument("--steps", type=int, default=1000, help="timed control steps per repeat")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--enki-steps", type=int, default=20000)
    ap.add_argument("--no-enki", action="store_true")
    ap.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    args = ap.parse_args(argv)

    rows: dict[str, Any] = {}
    for name in ("seeker", "proximal", "wander"):
        cfg = trial_config(name, args.robots, args.width, args.height)
        med, rates = median_rate(lambda s, c=cfg: time_simulation(c, args.steps, s),
                                 args.repeats)
        rows[name] = {"steps_per_s": med, "repeats": rates}
        print(f"{name:9s} {med:10.1f} steps/s  (median of {args.repeats})", flush=True)
    cfg = trial_config("wander", args.robots, args.width, args.height)
    med, rates = median_rate(lambda s: time_physics(cfg, args.steps * 5, s), args.repeats)
    rows["physics"] = {"steps_per_s": med, "repeats": rates}
    print(f"{'physics':9s} {med:10.1f} steps/s  (PhysicsWorld alone)", flush=True)
    if not args.no_enki:
        enki = time_enki(args.robots, args.enki_steps)
        rows["enki"] = {"steps_per_s": enki}
        shown = f"{enki:10.1f} steps/s" if isinstance(enki, float) else enki
        print(f"{'enki':9s} {shown}", flush=True)
    seeker = rows["seeker"]["steps_per_s"]
    ratios = {"seeker/wander": seeker / rows["wander"]["steps_per_s"],
              "seeker/physics": seeker / rows["physics"]["steps_per_s"]}
    if isinstance(rows.get("enki", {}).get("steps_per_s"), float):
        ratios["seeker/enki"] = seeker / rows["enki"]["steps_per_s"]
    for key, value in ratios.items():
        print(f"ratio {key:15s} {value:.3f}")
    if args.json:
        meta = {"robots": args.robots, "camera": [args.width, args.height],
                "steps": args.steps, "repeats": args.repeats, "python": sys.version.split()[0]}
        Path(args.json).write_text(json.dumps({"meta": meta, "rows": rows, "ratios": ratios},
                                              indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
