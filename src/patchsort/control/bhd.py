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
"""

from __future__ import annotations

import math
from enum import Enum

import numpy as np

from patchsort.config import Config
from patchsort.control.base import Command, Controller, Counters
from patchsort.control.clusters import ClusterView
from patchsort.control.navigation import Navigator
from patchsort.control.vfh import movement_command
from patchsort.percept import Percept


class State(Enum):
    FORWARD = "forward"
    PUSH = "push"
    BACKUP = "backup"
    TURN = "turn"


class BHDController(Controller):
    """The whole ``bhd`` controller: the code's state machine, one per robot.

    Attributes:
        state: the current ``State``.
        deposits: completed pushes (entries into PUSH).
    """

    name = "bhd"
    needs_local_map = True
    #: count pucks in blobs: the simulation resolves ``controller.clusters.area_by_range``
    needs_puck_area = True

    def __init__(self, config: Config, rng: np.random.Generator) -> None:
        self.params = config.controller.bhd
        self.rng = rng
        self.view = ClusterView(config)
        self.nav = Navigator(config)
        self.state = State.FORWARD
        self.deposits = 0
        self._steps = 0  # control steps in the current state
        self._turn_steps = 0
        self._turn_dir = 1

    @property
    def behaviour(self) -> str:
        """The current state's name ("push", "backup", ...): what views, outputs and the
        damage report show."""
        return self.state.value

    @property
    def counters(self) -> Counters:
        """Pushes into a cluster begun (``deposits``; bhd gathers pucks only passively)."""
        return Counters(deposits=self.deposits)

    def act(self, percept: Percept | None) -> Command:
        assert percept is not None, "these controllers read every frame"
        self._transition(percept)
        self._steps += 1
        return self._movement()

    def _enter(self, state: State) -> None:
        self.state = state
        self._steps = 0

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
                    self._start_turn(percept)
        elif self.state is State.PUSH:
            if self._steps >= p.push_in_steps:
                self._enter(State.BACKUP)
        elif self.state is State.BACKUP:
            if self._steps >= p.backup_steps:
                self._start_turn(percept)
        elif self._steps >= self._turn_steps:
            self._enter(State.FORWARD)

    def _start_turn(self, percept: Percept) -> None:
        """``initiateRandomTurn``: toward the freer side, a uniform number of steps."""
        self._enter(State.TURN)
        self._turn_dir = self.nav.freer_side(percept)
        p = self.params
        self._turn_steps = int(self.rng.integers(p.turn_min_steps, p.turn_max_steps + 1))

    def _movement(self) -> Command:
        if self.state in (State.FORWARD, State.PUSH):
            return movement_command(1.0, 0.0)
        if self.state is State.BACKUP:
            return movement_command(-1.0, 0.0)
        return movement_command(0.0, 0.5 * math.pi * self._turn_dir)

