"""``bhd``: Beckers, Holland & Deneubourg (1994) clustering, as the authors' code has it.

src/controllers/BHDController.java (the benchmark of the authors' Swarm Intelligence paper)
is a state machine of four states, rebuilt here state for state:

- FORWARD: drive straight. When the carried puck's cluster holds another puck (the carried
  puck touches a puck of its colour, ``getCarriedCluster().size > 1``), go to PUSH. When
  VFH+ finds no free direction ahead or only one beyond 45 degrees (pucks ignored), TURN.
- PUSH: straight on for ``push_in_steps`` (1), then BACKUP.
- BACKUP: reverse for ``backup_steps`` (5), then TURN.
- TURN: on the spot toward the freer image half, for a uniform ``turn_min_steps`` ..
  ``turn_max_steps`` (5-10, a quarter to a half turn), then FORWARD.

The robot gathers pucks only passively, in its gripper pocket; the deposit is the push and
the back-up, which leaves the carried puck at the cluster. Everything it reads is camera
output: the carried colour, the blobs (through ``control.clusters``) and the local map.
The skeleton it shares with the other baselines (the state timer, the random turn, the
commands of PUSH, BACKUP and TURN) is ``control.states.StateMachine``; the table is here.
"""

from __future__ import annotations

import math
from enum import StrEnum

import numpy as np

from patchsort.config import Config
from patchsort.control.base import Command
from patchsort.control.states import AHEAD, REVERSE, StateMachine
from patchsort.percept import NO_FACTS, Percept, SensorFacts


class State(StrEnum):
    FORWARD = "forward"
    PUSH = "push"
    BACKUP = "backup"
    TURN = "turn"


class BHDController(StateMachine[State]):
    """The whole ``bhd`` controller: the code's state machine, one per robot.

    Attributes:
        state: the current ``State`` (its value is the controller's ``behaviour``).
        deposits: completed pushes (entries into PUSH).
    """

    name = "bhd"

    def __init__(self, config: Config, rng: np.random.Generator,
                 facts: SensorFacts = NO_FACTS) -> None:
        p = config.controller.bhd
        super().__init__(config, rng, State.FORWARD, (p.turn_min_steps, p.turn_max_steps),
                         facts=facts)
        self.params = p

    def _transition(self, percept: Percept) -> None:
        p = self.params
        if self.state is State.FORWARD:
            carried = self.view.see(percept).carried
            if carried is not None and carried.size > 1:
                self._enter(State.PUSH)
                self.deposits += 1
            else:
                angle = self.nav.heading(percept, 0.0, ignore_pucks=True)
                if angle is None or abs(angle) > math.radians(p.obstacle_deg):
                    self._start_turn(percept, State.TURN)
        elif self.state is State.PUSH:
            if self._steps >= p.push_in_steps:
                self._enter(State.BACKUP)
        elif self.state is State.BACKUP:
            if self._steps >= p.backup_steps:
                self._start_turn(percept, State.TURN)
        elif self._turned():  # TURN
            self._enter(State.FORWARD)

    def _movement(self, percept: Percept) -> Command:
        if self.state in (State.FORWARD, State.PUSH):
            return AHEAD
        if self.state is State.BACKUP:
            return REVERSE
        return self.spin()
