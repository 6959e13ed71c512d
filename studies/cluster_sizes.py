"""How close the camera-only cluster sizes come to the code's view, and how far dead
reckoning drifts: the two places where bhd, probseek and cachecons depart from the code.

Runs ``cachecons`` (3 robots) and every ``--every`` steps compares, for each robot:

- sizes: the clusters ``control.clusters`` builds from the blobs (areas over a lone puck's)
  with the true clusters of the pucks inside the sensed area (the code's view: it counts
  each DotPuck; same 1.5-diameter link rule). Each true cluster is matched to the camera
  cluster of its colour with the nearest centroid (within 10 cm); reported: the share found,
  sized exactly, within one puck, and the share of (robot, colour) frames whose largest
  cluster (the cache rule's candidate) has the true largest size;
- drift: the distance between the odometry pose and the true pose (both in the robot's
  starting frame) after 100, 500, 1000 and 2000 steps, and the heading error.

    python studies/cluster_sizes.py [--steps 2000] [--every 10] [--seed 0]
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from patchsort.config import Config
from patchsort.control.clusters import Spot, _components
from patchsort.simulation import Simulation
from patchsort.world.bodies import RobotGeometry


def true_clusters(sim: Simulation, i: int, link: float, ahead: float, side: float,
                  cam_x: float) -> list[tuple[int, int, float, float]]:
    """(colour, size, x, y) of the true clusters of pucks inside robot ``i``'s sensed area,
    camera frame."""
    st = sim.state()
    x0, y0 = st.robot_xy[i]
    h = float(st.robot_heading[i])
    c, s = math.cos(h), math.sin(h)
    spots = []
    for (px, py), colour in zip(st.puck_xy.tolist(), st.puck_colour.tolist(), strict=True):
        dx, dy = px - x0, py - y0
        x, y = c * dx + s * dy - cam_x, -s * dx + c * dy
        if 0.0 < x <= ahead and abs(y) <= side:
            spots.append(Spot(x, y, int(colour), 1, link))
    out = []
    for colour in sorted({sp.colour for sp in spots}):
        for part in _components([sp for sp in spots if sp.colour == colour], link, 0.0):
            n = len(part)
            out.append((colour, n, sum(p.x for p in part) / n, sum(p.y for p in part) / n))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--every", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    cfg = Config.paper().with_overrides({"controller.name": "cachecons", "robots.count": 3})
    sim = Simulation(cfg, a.seed)
    cam_x = RobotGeometry.from_config(cfg).camera_x
    v = cfg.controller.vfh
    link = cfg.controller.clusters.link_diameters * cfg.pucks.diameter
    start = [(float(x), float(y), float(h)) for (x, y), h in
             zip(sim.state().robot_xy, sim.state().robot_heading, strict=True)]
    found = exact = within = total = 0
    largest_ok = largest_n = 0
    drift: dict[int, list[tuple[float, float]]] = {}
    for step in range(1, a.steps + 1):
        sim.step()
        if step in (100, 500, 1000, 2000):
            drift[step] = [_drift(sim, i, start[i]) for i in range(cfg.robots.count)]
        if step % a.every:
            continue
        for i, p in enumerate(sim.percepts()):
            layer = sim.controllers[i]
            seen = layer.view.see(p).raw
            truth = true_clusters(sim, i, link, v.map_forward, v.map_side, cam_x)
            for colour, size, x, y in truth:
                total += 1
                mine = [c for c in seen if c.colour == colour
                        and math.hypot(c.x - x, c.y - y) < 10.0]
                if not mine:
                    continue
                best = min(mine, key=lambda c: math.hypot(c.x - x, c.y - y))
                found += 1
                exact += best.size == size
                within += abs(best.size - size) <= 1
            for colour in {t[0] for t in truth}:
                true_max = max(t[1] for t in truth if t[0] == colour)
                cam = [c.size for c in seen if c.colour == colour]
                largest_n += 1
                largest_ok += bool(cam) and max(cam) == true_max
    print(f"true clusters in view: {total}; found {found / total:.1%}, sized exactly "
          f"{exact / total:.1%}, within one puck {within / total:.1%}")
    print(f"largest cluster per colour in view sized right: {largest_ok / largest_n:.1%} "
          f"of {largest_n}")
    for step, errs in drift.items():
        pos = np.mean([e[0] for e in errs])
        head = np.mean([e[1] for e in errs])
        print(f"odometry after {step} steps: position error {pos:.1f} cm, heading "
              f"{math.degrees(head):.1f} deg (mean of {len(errs)} robots)")


def _drift(sim: Simulation, i: int, start: tuple[float, float, float]
           ) -> tuple[float, float]:
    """(position error cm, |heading error| rad) of robot ``i``'s odometry."""
    odo = sim.controllers[i].odometry  # type: ignore[attr-defined]
    x0, y0, h0 = start
    st = sim.state()
    dx, dy = float(st.robot_xy[i][0]) - x0, float(st.robot_xy[i][1]) - y0
    c, s = math.cos(h0), math.sin(h0)
    tx, ty = c * dx + s * dy, -s * dx + c * dy
    th = math.remainder(float(st.robot_heading[i]) - h0, math.tau)
    return (math.hypot(odo.x - tx, odo.y - ty), abs(math.remainder(odo.heading - th,
                                                                   math.tau)))


if __name__ == "__main__":
    main()
