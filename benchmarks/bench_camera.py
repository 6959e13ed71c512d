"""Camera benchmark: time per robot frame (render + percept) beside the physics step.

Median of several repetitions, each timing many ``Sensor.sense`` calls on states of a
running simulation (4 robots by default), at 80 x 60, 160 x 120 and 320 x 240 with 30 and
300 pucks, and a physics-only step (``PhysicsWorld.step``) in the same run.

    python benchmarks/bench_camera.py [--robots 4] [--reps 7] [--calls 100]
"""

from __future__ import annotations

import argparse
import statistics
import time

from patchsort import Config, Simulation
from patchsort.vision import Sensor


def _median_time(fn, calls: int, reps: int) -> float:
    fn()
    out = []
    for _ in range(reps):
        t = time.perf_counter()
        for _ in range(calls):
            fn()
        out.append((time.perf_counter() - t) / calls)
    return statistics.median(out)


def _config(width: int, pucks: int, robots: int) -> Config:
    return Config.paper().with_overrides({
        "camera.width": width, "camera.height": width * 3 // 4, "robots.count": robots,
        "pucks.per_colour": pucks // 3, "controller.name": "wander"})


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=4)
    ap.add_argument("--reps", type=int, default=7)
    ap.add_argument("--calls", type=int, default=100)
    ap.add_argument("--steps", type=int, default=200, help="simulate this far first")
    args = ap.parse_args()
    base = Simulation(_config(160, 30, args.robots), seed=1)
    base.step(args.steps)
    physics = _median_time(base.world.step, args.calls, args.reps)
    print(f"physics step (PhysicsWorld.step, {args.robots} robots, 30 pucks): "
          f"{physics * 1e6:8.1f} us")
    print(f"{'resolution':>12} {'pucks':>6} {'us/frame':>9} {'render':>8} {'ns/pixel':>9} "
          f"{'x physics':>10}")
    for width in (80, 160, 320):
        for pucks in (30, 300):
            sim = Simulation(_config(width, pucks, args.robots), seed=1)
            sim.step(args.steps)
            sensor = Sensor(sim.config)
            state = sim.state()
            per = _median_time(lambda s=sensor, st=state: s.sense(st), args.calls,
                               args.reps) / args.robots
            ren = _median_time(lambda s=sensor, st=state: s.render(st), args.calls,
                               args.reps) / args.robots
            npx = width * width * 3 // 4
            print(f"{width:>5} x {width * 3 // 4:<4} {pucks:>6} {per * 1e6:9.1f} "
                  f"{ren * 1e6:8.1f} {per / npx * 1e9:9.2f} {per / physics:10.2f}")


if __name__ == "__main__":
    main()
