"""Robots replaying a planned cycle are not given a frame, and nothing they do changes."""

from __future__ import annotations

import numpy as np
import pytest

from patchsort.config import Config
from patchsort.control.arbiter import Subsumption
from patchsort.simulation import Simulation


def _run(controller: str, skip: bool, steps: int = 500) -> Simulation:
    cfg = Config.paper().with_overrides({"controller.name": controller, "robots.count": 5})
    sim = Simulation(cfg, seed=4)
    sim.skip_blind_frames = skip
    sim.step(steps)
    return sim


@pytest.mark.parametrize("controller", ["seeker", "proximal"])
def test_skipping_blind_frames_gives_the_same_trial_bit_for_bit(controller: str) -> None:
    fast, full = _run(controller, True), _run(controller, False)
    assert fast.frames_skipped > 100, "the run should contain cycles to skip frames in"
    assert full.frames_skipped == 0
    a, b = fast.state(), full.state()
    assert np.array_equal(a.puck_xy, b.puck_xy) and np.array_equal(a.robot_xy, b.robot_xy)
    assert np.array_equal(a.robot_heading, b.robot_heading)
    assert fast.log == full.log


def test_a_blind_behaviour_needs_no_percept_but_others_do() -> None:
    sim = _run("seeker", True, steps=0)
    ctl = sim.controllers[0]
    assert isinstance(ctl, Subsumption)
    assert ctl.wants_percept()
    with pytest.raises(TypeError):
        ctl.act(None)
    escape = ctl.layer("escape")
    escape._plan.extend([(0.5, 0.1)] * 3)  # mid-cycle: replaying its command
    ctl._current = escape
    assert not ctl.wants_percept()
    assert ctl.act(None) == (0.5, 0.1)
