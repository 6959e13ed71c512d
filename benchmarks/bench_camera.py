"""Camera benchmark: time per robot frame (render + percept) beside the physics step.

States are snapshots of a running SEEKER trial (every ``--every`` steps), so it covers
ordinary moments and crowded ones (robots face to face, pucks in scoops). For each state the
time of ``Sensor.sense`` over all robots is the median of ``--reps`` repetitions of
``--calls`` calls; the figure reported is the median over states, per robot frame, at
80 x 60, 160 x 120 and 320 x 240 with 30 and 300 pucks. The physics-only step
(``PhysicsWorld.step``) is measured in the same run, the same way. Times are this process's
CPU time (``time.process_time``), so other work on a shared machine does not inflate them;
everything here is single-threaded.

    python benchmarks/bench_camera.py [--robots 4] [--states 20] [--reps 5] [--calls 20]
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

from patchsort import Config, Simulation
from patchsort.camera.sensor import Sensor
from patchsort.world.state import WorldState


def median_time(fn: Callable[[], object], calls: int, reps: int) -> float:
    fn()
    out = []
    for _ in range(reps):
        t = time.process_time()
        for _ in range(calls):
            fn()
        out.append((time.process_time() - t) / calls)
    return statistics.median(out)


def make_config(width: int, pucks: int, robots: int) -> Config:
    return Config.paper().with_overrides({
        "camera.width": width, "camera.height": width * 3 // 4, "robots.count": robots,
        "pucks.per_colour": pucks // 3, "controller.name": "seeker"})


def trial_states(config: Config, n: int, every: int) -> list[WorldState]:
    sim = Simulation(config, seed=1)
    states = []
    for _ in range(n):
        sim.step(every)
        states.append(sim.state())
    return states


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=4)
    ap.add_argument("--states", type=int, default=20)
    ap.add_argument("--every", type=int, default=25, help="control steps between states")
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--calls", type=int, default=20)
    args = ap.parse_args()
    n = args.robots
    base = Simulation(make_config(160, 30, n), seed=1)
    base.step(args.every)
    physics = median_time(base.world.step, 10 * args.calls, args.reps)
    print(f"physics step (PhysicsWorld.step, {n} robots, 30 pucks): {physics * 1e6:.1f} us; "
          f"a control step is {base.config.physics.substeps} of them")
    print(f"{'resolution':>11} {'pucks':>6} {'us/frame':>9} {'render':>8} {'worst':>8} "
          f"{'ns/pixel':>9} {'x physics':>10}")
    for width in (80, 160, 320):
        for pucks in (30, 300):
            config = make_config(width, pucks, n)
            sensor = Sensor(config)
            sense, render = [], []
            for st in trial_states(config, args.states, args.every):
                sense.append(median_time(lambda s=st, z=sensor: z.sense(s), args.calls,
                                         args.reps) / n)
                render.append(median_time(lambda s=st, z=sensor: z.render(s), args.calls,
                                          args.reps) / n)
            per = statistics.median(sense)
            npx = width * width * 3 // 4
            print(f"{width:>4} x {width * 3 // 4:<4} {pucks:>6} {per * 1e6:9.1f} "
                  f"{statistics.median(render) * 1e6:8.1f} {max(sense) * 1e6:8.1f} "
                  f"{per / npx * 1e9:9.2f} {per / physics:10.2f}")


if __name__ == "__main__":
    main()
