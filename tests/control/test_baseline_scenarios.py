"""bhd, probseek and cachecons through the real camera: a BHD deposit as in the paper's
figure-2 tests, and short seeded trials that run and repeat bit for bit."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from patchsort.config import Config
from patchsort.control.bhd import State
from patchsort.simulation import Simulation
from patchsort.world.bodies import RobotGeometry

GEOM = RobotGeometry.from_config(Config.paper())
HELD = GEOM.gripper_centre - 0.4  # against the back of the pocket's arc
D = 6.3


def scenario(pucks: list[tuple[float, float, str]], robot: tuple[float, float, float],
             controller: str, **overrides: Any) -> Simulation:
    cfg = Config.paper().with_overrides({
        "layout.pucks": [list(p) for p in pucks], "layout.robots": [list(robot)],
        "robots.count": 1, "controller.name": controller, **overrides})
    return Simulation(cfg, seed=0)


@pytest.mark.parametrize("y0, side", [(38.0, -1), (-38.0, 1)])
def test_laden_bhd_robot_meeting_a_puck_pushes_backs_up_and_turns_to_the_freer_side(
        y0: float, side: int) -> None:
    """The rim is 17.5 cm to one side: the turn goes the other way, for 5-10 steps, and the
    carried puck stays with the one it met."""
    sim = scenario([(HELD, y0, "green"), (HELD + D + 6.0, y0, "green")], (0.0, y0, 0.0),
                   "bhd")
    bhd = sim.controllers[0]
    states, headings = [], []
    for _ in range(30):
        sim.step()
        states.append(bhd.state)
        headings.append(float(sim.state().robot_heading[0]))
        if len(states) > 1 and states[-1] is State.FORWARD and states[-2] is State.TURN:
            break
    first = states.index(State.PUSH)
    assert states[:first] == [State.FORWARD] * first and first <= 3
    assert states[first:first + 6] == [State.PUSH] + [State.BACKUP] * 5
    turn = [s for s in states if s is State.TURN]
    assert 5 <= len(turn) <= 10 and states[-1] is State.FORWARD
    start = first + 5  # heading when the turn began
    assert side * (headings[start + len(turn)] - headings[start]) > math.radians(60)
    assert sim.carrying_truth()[0] is None
    xy = sim.state().puck_xy
    assert np.linalg.norm(xy[0] - xy[1]) < D + 1.5  # left touching the puck it met


@pytest.mark.parametrize("name", ["bhd", "probseek", "cachecons"])
def test_short_trial_runs_and_repeats_for_a_seed(name: str) -> None:
    cfg = Config.paper().with_overrides({"controller.name": name, "robots.count": 3,
                                         "metrics.log_every": 50})
    runs = []
    for _ in range(2):
        sim = Simulation(cfg, seed=5)
        seen: set[str] = set()
        for _ in range(200):
            sim.step()
            seen.update(sim.behaviours())
        runs.append((sim.log, sim.state().puck_xy.copy(), sim.state().robot_xy.copy(), seen))
    (log_a, pucks_a, robots_a, seen_a), (log_b, pucks_b, robots_b, _) = runs
    assert log_a == log_b
    assert np.array_equal(pucks_a, pucks_b) and np.array_equal(robots_a, robots_b)
    assert len(seen_a) >= 3  # the state machine moved through its states
    # what a baseline reports as its behaviour (views, final_state.json) is its state
    assert sim.behaviours() == [c.state.value for c in sim.controllers]  # type: ignore[attr-defined]
