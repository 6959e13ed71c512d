"""The paper's figures 2 and 4 as scenarios through the real camera, built with [layout].

Geometry at the defaults (SPEC 1-2, read from the config): the camera is ``CAM`` (3.73)
ahead of the robot's centre, 2.52 behind the hull's front edge; the gripper pocket's centre
is 6.12 ahead of the camera, and a puck centred ``HELD`` ahead on the axis rests at the back
of the pocket. The backup zone BZ (rows 76-90) images the floor about 10.8-18 cm ahead of
the camera; a single puck on the axis lies wholly in it while its centre is about 13.0-15.2
cm ahead of the camera, two side by side about 12.8-15.0 (``derive_thresholds``'s
placements), so pucks centred ``IN_BZ`` (13.75 ahead of the camera) lie wholly in it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from patchsort.config import Config
from patchsort.simulation import Simulation
from patchsort.world.bodies import RobotGeometry

GEOM = RobotGeometry.from_config(Config.paper())
CAM = GEOM.camera_x
HELD = GEOM.gripper_centre - 0.4  # against the back of the pocket's arc
IN_BZ = CAM + 13.75
D = 6.3  # puck diameter
RED, GREEN, PINK = 0, 1, 2


def scenario(pucks: list[tuple[float, float, str]],
             robots: list[tuple[float, float, float]] = ((0.0, 0.0, 0.0),),
             controller: str = "proximal", **overrides: Any) -> Simulation:
    cfg = Config.paper().with_overrides({
        "layout.pucks": [list(p) for p in pucks],
        "layout.robots": [list(r) for r in robots],
        "robots.count": len(robots), "controller.name": controller, **overrides})
    return Simulation(cfg, seed=0)


def run_while(sim: Simulation, robot: int, behaviour: str, limit: int) -> list[str]:
    """Step while ``robot`` runs ``behaviour`` (at most ``limit`` steps); the names seen."""
    seen = []
    for _ in range(limit):
        sim.step()
        seen.append(sim.behaviours()[robot])
        if seen[-1] != behaviour:
            break
    return seen


def controller(sim: Simulation, i: int = 0) -> Any:
    return sim.controllers[i]


# ---- figure 2 -----------------------------------------------------------------------------
def test_scenario_a_heterogeneous_cluster_does_not_trigger() -> None:
    sim = scenario([(IN_BZ, -D / 2 - 0.05, "red"), (IN_BZ, D / 2 + 0.05, "green")])
    p = sim.percepts()[0]
    assert p.bz[RED] > 0 and p.bz[GREEN] > 0
    assert controller(sim).layer("colour_back_up").classify(p) is None
    x0 = sim.state().robot_xy[0, 0]
    seen = []
    for _ in range(3):
        sim.step()
        seen.append(sim.behaviours()[0])
    assert seen == ["straight"] * 3
    assert sim.state().robot_xy[0, 0] - x0 > 5.0  # the robot drove on, into the cluster


def test_scenario_b_deposit_cycle_leaves_the_puck_at_the_cluster() -> None:
    sim = scenario([(HELD, 0.0, "green"), (IN_BZ + 1.3, 0.0, "green")])
    p = sim.percepts()[0]
    assert p.carrying == GREEN and sim.carrying_truth()[0] == GREEN
    ctl = controller(sim)
    assert ctl.layer("colour_back_up").classify(p) == "deposit"
    seen = run_while(sim, 0, "colour_back_up", 40)
    assert seen[0] == "colour_back_up" and ctl.layer("colour_back_up").deposits == 1
    assert len(seen) >= 3 + 5 + 5  # forward, back up, turn of at least 90 degrees
    assert sim.carrying()[0] is None and sim.carrying_truth()[0] is None
    xy = sim.state().puck_xy
    assert np.linalg.norm(xy[0] - xy[1]) < D + 1.0  # the two greens touch
    from patchsort.metrics import sorting_metrics

    sm = sorting_metrics(xy, sim.state().puck_colour, sim.config)
    assert sm.largest[GREEN] == 2


def test_scenario_c_cluster_partly_in_bz_counts_as_one_puck() -> None:
    # a line of three greens pointing away: only the nearest lies in BZ
    greens = [(IN_BZ + k * (D + 0.1), 0.0, "green") for k in range(3)]
    sim = scenario([(HELD, 0.0, "red"), *greens])
    p = sim.percepts()[0]
    cbu = controller(sim).layer("colour_back_up")
    assert p.carrying == RED
    assert 0 < p.bz[GREEN] <= cbu.tau_no_match and p.bz[GREEN] > cbu.tau_match
    sim.step()
    assert sim.behaviours()[0] == "straight" and cbu.turns == 0


def test_scenario_d_turning_cycle_preserves_a_two_puck_cluster() -> None:
    sim = scenario([(HELD, 0.0, "red"), (IN_BZ, -D / 2 - 0.05, "green"),
                    (IN_BZ, D / 2 + 0.05, "green")])
    p = sim.percepts()[0]
    cbu = controller(sim).layer("colour_back_up")
    assert p.carrying == RED and p.bz[GREEN] > cbu.tau_no_match
    before = sim.state().puck_xy[1:].copy()
    seen = run_while(sim, 0, "colour_back_up", 40)
    assert seen[0] == "colour_back_up" and cbu.turns == 1 and cbu.deposits == 0
    assert len(seen) - 1 >= 5  # at least 90 degrees on the spot
    sim.step(5)  # and drive off
    after = sim.state().puck_xy[1:]
    assert np.abs(after - before).max() < 1.0
    assert sim.carrying()[0] == RED and sim.carrying_truth()[0] == RED


# ---- figure 4 -----------------------------------------------------------------------------
def test_figure_4_unladen_targets_the_smaller_isolated_puck_away_from_robots() -> None:
    pucks = [
        (45.0, 24.0, "red"),                   # next to the other robot: filtered out
        (32.0, -12.0, "red"),                  # the nearer isolated red: smaller ground area
        (62.0, 10.0, "red"),                   # a farther isolated red
        (55.0, -30.0, "green"), (55.0 + D + 0.1, -30.0, "green"),
        (55.0 + (D + 0.1) / 2, -30.0 - 5.6, "green"),
    ]
    robots = [(0.0, 0.0, 0.0), (47.0, 34.0, 90.0)]
    sim = scenario(pucks, robots, controller="seeker", **{"controller.escape.k": 0.0})
    p = sim.percepts()[0]
    seek = controller(sim).layer("colour_seek")
    reds = sorted((b for b in p.blobs if b.colour == RED), key=lambda b: b.col)
    greens = [b for b in p.blobs if b.colour == GREEN]
    assert len(reds) == 3 and len(greens) == 1
    near = [b for b in reds if b.near_robot]
    assert len(near) == 1 and near[0].bearing > 0.4  # the red beside the robot, to the left
    free = [b for b in reds if not b.near_robot]
    assert greens[0].area > max(b.area for b in free)
    assert seek.ready(p)
    assert seek.target is min(free, key=lambda b: b.area)
    assert seek.target.bearing < 0  # the nearer red, to the right
    seek.target = None
    sim.step()
    assert sim.behaviours()[0] == "colour_seek"
    assert controller(sim).target is not None and controller(sim).target.colour == RED


def target_clusters(pair_x: float, pair_y: float, hysteresis_px: float, steps: int) -> str:
    """A laden robot between two equal green pairs at (x, +-y): per step, which pair its
    target lies at ("L"/"R", "-" for no target, "B" while colour_back_up runs)."""
    pair = [(pair_x, pair_y), (pair_x + D + 0.1, pair_y)]
    pucks = [(-60.0 + HELD, 0.0, "green")]
    pucks += [(x, sy * y, "green") for sy in (1, -1) for x, y in pair]
    sim = scenario(pucks, robots=[(-60.0, 0.0, 0.0)], controller="seeker",
                   **{"controller.colour_seek.hysteresis_px": hysteresis_px})
    assert sim.percepts()[0].carrying == GREEN
    centres = {"L": np.array([pair_x + D / 2, pair_y]), "R": np.array([pair_x + D / 2, -pair_y])}
    seq = ""
    for _ in range(steps):
        st = sim.state()  # the pose the target was seen from
        sim.step()
        t = controller(sim).target
        if t is None:
            seq += "B" if sim.behaviours()[0] == "colour_back_up" else "-"
            continue
        h = st.robot_heading[0]
        cam = st.robot_xy[0] + CAM * np.array([math.cos(h), math.sin(h)])
        seen = cam + t.distance * np.array([math.cos(h + t.bearing), math.sin(h + t.bearing)])
        seq += min(centres, key=lambda k: float(np.linalg.norm(centres[k] - seen)))
    return seq


def test_laden_seeks_the_largest_matching_cluster_and_hysteresis_holds_it() -> None:
    seq = target_clusters(20.0, 30.0, hysteresis_px=10.0, steps=30)
    first = seq[0]
    assert first in "LR"
    held = len(seq) - len(seq.lstrip(first))
    # one pair, frame after frame, all the way in (about 4 cm a step over 75 cm: at least
    # 15 frames) ...
    assert held >= 15, seq
    assert "B" in seq[held:held + 2], seq  # ... until colour_back_up deposits there
    # without the hysteresis the noisy ground areas make it flip between the pairs
    free = target_clusters(20.0, 30.0, hysteresis_px=1000.0, steps=20)
    pairs = zip(free, free[1:], strict=False)
    flips = sum(a != b for a, b in pairs if a in "LR" and b in "LR")
    assert flips >= 5, free
