"""Scan a long wandering run for puck-puck overlap: every control step over a threshold.

The run of ``tests/world/test_invariants.py::test_long_run_invariants_200k_physics_steps``
(5 wandering robots, seed 11, 200,000 physics steps). Prints each control step whose
largest overlap exceeds ``--above`` cm, with the distance from the overlapping puck to the
nearest robot centre, then the counts over 0.6 cm and over the invariant tests' bound.

    python studies/overlap_scan.py [--physics-steps 200000] [--seed 11] [--above 0.6]
"""

from __future__ import annotations

import argparse

import numpy as np

from patchsort.config import Config
from patchsort.simulation import Simulation

OVERLAP_TOL = 1.05  # tests/world/test_invariants.py


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--physics-steps", type=int, default=200_000)
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--above", type=float, default=0.6)
    a = ap.parse_args()
    cfg = Config.paper().with_overrides({"controller.name": "wander", "robots.count": 5})
    sim = Simulation(cfg, a.seed)
    r = cfg.pucks.radius
    n = a.physics_steps // cfg.physics.substeps
    over: list[float] = []
    for k in range(n):
        sim.step(1)
        st = sim.state()
        g = np.hypot(*(st.puck_xy[:, None] - st.puck_xy[None]).transpose(2, 0, 1))
        np.fill_diagonal(g, np.inf)
        ov = 2 * r - float(g.min())
        if ov > a.above:
            i = np.unravel_index(g.argmin(), g.shape)[0]
            d = float(np.hypot(*(st.robot_xy - st.puck_xy[i]).T).min())
            over.append(ov)
            print(f"step {k + 1}: overlap {ov:.3f} cm, nearest robot {d:.1f} cm", flush=True)
    big = sum(o > OVERLAP_TOL for o in over)
    print(f"{n} control steps: {len(over)} over {a.above} cm, {big} over {OVERLAP_TOL} cm, "
          f"max {max(over, default=0.0):.3f} cm")


if __name__ == "__main__":
    main()
