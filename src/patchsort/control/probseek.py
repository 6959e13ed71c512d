"""``probseek``: Deneubourg et al. (1991) pick-up and drop on visible cluster sizes.

The authors' src/controllers/ProbSeekController.java replaces Deneubourg's memory of
encounters by the sizes of the clusters in view, chosen by an ``ExtremaSelector``
(``control.clusters``). Its seven states, rebuilt state for state:

- PU_SCAN (unladen): wander with VFH+ and Gaussian heading noise (s.d. ``wander_sd``);
  each step the smallest kept cluster is targeted with probability (k1 / (k1 + size))^2,
  one puck of it (its edge puck) as the target.
- PU_TARGET: steer at the target, re-found each frame as the puck nearest its last place
  (within ``prediction_distance``); lost, or more than ``pick_up_steps`` steps: PU_SCAN.
  Laden: DE_SCAN.
- DE_SCAN (laden): wander likewise; the largest kept cluster of the carried colour is
  targeted with probability (size / (k2 + size))^2.
- DE_TARGET: steer at it; when the held puck's cluster holds another puck, DE_PUSH; lost, or
  more than ``placement_steps``: DE_SCAN. Unladen: PU_SCAN.
- DE_PUSH 1 step, DE_BACKUP 5, DE_TURN to the freer side for 5-10 steps, then PU_SCAN.

Cluster sizes are the camera's (blob areas, ``control.clusters``), where the code counts its
DotPucks' centre dots; both are what a camera gives, no simulator knowledge. The skeleton
shared with the other baselines (state timer, random turn, the tail's commands) is
``control.states.StateMachine``; the table is here.
"""

from __future__ import annotations

from enum import StrEnum

import numpy as np

from patchsort.config import Config
from patchsort.control.base import Command
from patchsort.control.clusters import (
    Cluster,
    ExtremaSelector,
    Seen,
    match_target,
    select_target,
)
from patchsort.control.states import AHEAD, REVERSE, StateMachine
from patchsort.control.vfh import movement_command
from patchsort.percept import NO_FACTS, Percept, SensorFacts


class State(StrEnum):
    PU_SCAN = "pu_scan"
    PU_TARGET = "pu_target"
    DE_SCAN = "de_scan"
    DE_TARGET = "de_target"
    DE_PUSH = "de_push"
    DE_BACKUP = "de_backup"
    DE_TURN = "de_turn"


class ProbSeekController(StateMachine[State]):
    """The whole ``probseek`` controller: the code's state machine, one per robot.

    Attributes:
        state: the current ``State`` (its value is the controller's ``behaviour``).
        goal: the cluster (or puck) steered at in a target state (camera frame; the
            video's seek-target mark reads ``target``, a blob, so this is not it).
        pickups, deposits: entries into DE_SCAN from PU_TARGET, and into DE_PUSH.
    """

    name = "probseek"

    def __init__(self, config: Config, rng: np.random.Generator,
                 facts: SensorFacts = NO_FACTS) -> None:
        p = config.controller.probseek
        super().__init__(config, rng, State.PU_SCAN, (p.turn_min_steps, p.turn_max_steps),
                         facts=facts)
        self.params = p
        self.selector = ExtremaSelector(p.k1, p.k2, rng, p.always_target_isolated)
        self.goal: Cluster | None = None

    def _transition(self, percept: Percept) -> None:
        p = self.params
        seen = self.view.see(percept)
        carrying = seen.carrying is not None
        s = self.state
        if s is State.PU_SCAN:
            if carrying:
                self._enter(State.DE_SCAN)
            else:
                self._acquire(seen, State.PU_TARGET, largest=False)
        elif s is State.PU_TARGET:
            if carrying:
                self.pickups += 1
                self._enter(State.DE_SCAN)
            else:
                self._follow(seen, State.PU_SCAN, p.pick_up_steps)
        elif s is State.DE_SCAN:
            if not carrying:
                self._enter(State.PU_SCAN)
            else:
                self._acquire(seen, State.DE_TARGET, largest=True)
        elif s is State.DE_TARGET:
            carried = seen.carried
            if not carrying:
                self._enter(State.PU_SCAN)
            elif carried is not None and carried.size > 1:
                self.deposits += 1
                self._enter(State.DE_PUSH)
            else:
                self._follow(seen, State.DE_SCAN, p.placement_steps)
        elif s is State.DE_PUSH:
            if self._steps >= p.push_in_steps:
                self._enter(State.DE_BACKUP)
        elif s is State.DE_BACKUP:
            if self._steps >= p.backup_steps:
                self._start_turn(percept, State.DE_TURN)
        elif self._turned():  # DE_TURN
            self._enter(State.PU_SCAN)

    def _acquire(self, seen: Seen, target_state: State, largest: bool) -> None:
        """A scan state's draw for a target (``selectTarget(carrying, !carrying)``)."""
        self.goal = select_target(self.selector, self.view, seen, largest,
                                  isolate=not largest)
        if self.goal is not None:
            self._enter(target_state)

    def _follow(self, seen: Seen, scan: State, limit: int) -> None:
        """Keep the target if it is found again and time remains, else back to ``scan``."""
        assert self.goal is not None
        self.goal = match_target(self.view, seen, self.goal,
                                 self.params.prediction_distance)
        if self.goal is None or self._steps > limit:
            self._enter(scan)

    def _movement(self, percept: Percept) -> Command:
        s = self.state
        if s in (State.PU_SCAN, State.DE_SCAN):
            noise = self.params.wander_sd * float(self.rng.standard_normal())
            return self.nav.steer(percept, noise)
        if s in (State.PU_TARGET, State.DE_TARGET):
            assert self.goal is not None
            return movement_command(1.0, self.goal.bearing)
        if s is State.DE_PUSH:
            return AHEAD
        if s is State.DE_BACKUP:
            return REVERSE
        return self.spin()
