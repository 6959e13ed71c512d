"""The state-machine base of the code's baselines (``control.states``): a step without a
percept is an error even under ``python -O``, the state is what observers see, and the
shared tail (PUSH -> BACKUP -> TURN) runs the same in bhd and probseek."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from baseline_helpers import GREEN, blob_at, config, percept

from patchsort.control.base import Counters
from patchsort.control.bhd import BHDController
from patchsort.control.bhd import State as BHD
from patchsort.control.cachecons import CacheConsController
from patchsort.control.probseek import ProbSeekController
from patchsort.control.probseek import State as PS
from patchsort.control.states import AHEAD, REVERSE, StateMachine

MACHINES = [BHDController, ProbSeekController, CacheConsController]
SRC = Path(__file__).resolve().parents[2] / "src"


@pytest.mark.parametrize("cls", MACHINES)
def test_a_step_without_a_percept_is_a_clear_error(cls: type[StateMachine[Any]]) -> None:
    ctl = cls(config(), np.random.default_rng(0))
    assert ctl.wants_percept()
    with pytest.raises(TypeError, match=f"the {cls.name} controller reads every frame"):
        ctl.act(None)


def test_the_check_survives_python_O() -> None:
    """``python -O`` strips asserts; the check is a raise, so it stays."""
    code = ("import numpy as np\n"
            "from patchsort.config import Config\n"
            "from patchsort.control.bhd import BHDController\n"
            "cfg = Config.paper().with_overrides({'controller.clusters.area_of_one': 40.0})\n"
            "ctl = BHDController(cfg, np.random.default_rng(0))\n"
            "try:\n    ctl.act(None)\nexcept TypeError as e:\n    print('raised', e)\n")
    out = subprocess.run([sys.executable, "-O", "-c", code], capture_output=True, text=True,
                         env={"PYTHONPATH": str(SRC), "PATH": ""}, check=True).stdout
    assert out.startswith("raised the bhd controller reads every frame")


def test_bhd_reports_its_state_and_counts_its_pushes() -> None:
    """A laden robot whose held puck touches another: PUSH, 5 x BACKUP, a 5-10 step TURN,
    FORWARD; ``behaviour`` names each state and ``counters`` the one push."""
    ctl = BHDController(config(), np.random.default_rng(1))
    touching = percept(blob_at(9.0, 0.0, GREEN, touches_gripper=True), carrying=GREEN)
    seen, commands = [], []
    for _ in range(20):
        commands.append(ctl.act(touching if ctl.state is BHD.FORWARD else percept()))
        seen.append(ctl.behaviour)
        if ctl.state is BHD.FORWARD and len(seen) > 1:
            break
    assert seen[:6] == ["push"] + ["backup"] * 5
    assert commands[0] == AHEAD and commands[1:6] == [REVERSE] * 5
    turns = seen[6:-1]
    assert 5 <= len(turns) <= 10 and set(turns) == {"turn"} and seen[-1] == "forward"
    assert ctl.counters == Counters(deposits=1)


def test_probseek_runs_the_same_tail_and_names_its_states() -> None:
    ctl = ProbSeekController(config(**{"controller.probseek.k2": -1.0}),
                             np.random.default_rng(2))
    far = percept(blob_at(25.0, 0.0, GREEN, pucks=3), carrying=GREEN)
    ctl.act(far)
    ctl.act(far)
    assert ctl.behaviour == "de_target" and ctl.counters == Counters()
    touching = percept(blob_at(ctl.view.held_x + 6.5, 0.0, GREEN), carrying=GREEN)
    commands = [ctl.act(touching)]
    seen = [ctl.behaviour]
    for _ in range(6):
        commands.append(ctl.act(percept()))
        seen.append(ctl.behaviour)
    assert seen == ["de_push"] + ["de_backup"] * 5 + ["de_turn"]
    assert commands[0] == AHEAD and commands[1:6] == [REVERSE] * 5
    assert ctl.state is PS.DE_TURN and ctl.counters == Counters(deposits=1)


def test_cachecons_has_no_random_turn() -> None:
    ctl = CacheConsController(config(), np.random.default_rng(0))
    with pytest.raises(RuntimeError, match="no random turn"):
        ctl._start_turn(percept(), ctl.state)
