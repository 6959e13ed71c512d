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
DotPucks' centre dots; both are what a camera gives, no simulator knowledge.
"""

from __future__ import annotations

import math
from enum import Enum

import numpy as np

from patchsort.config import Config
from patchsort.control.base import Command, Controller, Counters
from patchsort.control.clusters import (
    Cluster,
    ClusterView,
    ExtremaSelector,
    Seen,
    match_target,
    select_target,
)
from patchsort.control.navigation import Navigator
from patchsort.control.vfh import movement_command
from patchsort.percept import Percept


class State(Enum):
    PU_SCAN = "pu_scan"
    PU_TARGET = "pu_target"
    DE_SCAN = "de_scan"
    DE_TARGET = "de_target"
    DE_PUSH = "de_push"
    DE_BACKUP = "de_backup"
    DE_TURN = "de_turn"


class ProbSeekController(Controller):
    """The whole ``probseek`` controller: the code's state machine, one per robot.

    Attributes:
        state: the current ``State``.
        goal: the cluster (or puck) steered at in a target state (camera frame; the
            video's seek-target mark reads ``target``, a blob, so this is not it).
        pickups, deposits: entries into DE_SCAN from PU_TARGET, and into DE_PUSH.
    """

    name = "probseek"
    needs_local_map = True
    #: count pucks in blobs: the simulation resolves ``controller.clusters.area_by_range``
    needs_puck_area = True

    def __init__(self, config: Config, rng: np.random.Generator) -> None:
        p = config.controller.probseek
        self.params = p
        self.rng = rng
        self.view = ClusterView(config)
        self.nav = Navigator(config)
        self.selector = ExtremaSelector(p.k1, p.k2, rng, p.always_target_isolated)
        self.state = State.PU_SCAN
        self.goal: Cluster | None = None
        self.pickups = 0
        self.deposits = 0
        self._steps = 0
        self._turn_steps = 0
        self._turn_dir = 1

    @property
    def behaviour(self) -> str:
        """The current state's name ("push", "backup", ...): what views, outputs and the
        damage report show."""
        return self.state.value

    @property
    def counters(self) -> Counters:
        """Pushes into a cluster begun (``deposits``) and purposeful pick-ups."""
        return Counters(deposits=self.deposits, pickups=self.pickups)

    def act(self, percept: Percept | None) -> Command:
        assert percept is not None, "these controllers read every frame"
        seen = self.view.see(percept)
        self._transition(percept, seen)
        self._steps += 1
        return self._movement(percept)

    def _enter(self, state: State) -> None:
        self.state = state
        self._steps = 0

    def _transition(self, percept: Percept, seen: Seen) -> None:
        p = self.params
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
                self._start_turn(percept)
        elif self._steps >= self._turn_steps:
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

    def _start_turn(self, percept: Percept) -> None:
        self._enter(State.DE_TURN)
        self._turn_dir = self.nav.freer_side(percept)
        p = self.params
        self._turn_steps = int(self.rng.integers(p.turn_min_steps, p.turn_max_steps + 1))

    def _movement(self, percept: Percept) -> Command:
        s = self.state
        if s in (State.PU_SCAN, State.DE_SCAN):
            noise = self.params.wander_sd * float(self.rng.standard_normal())
            return self.nav.steer(percept, noise)
        if s in (State.PU_TARGET, State.DE_TARGET):
            assert self.goal is not None
            return movement_command(1.0, self.goal.bearing)
        if s is State.DE_PUSH:
            return movement_command(1.0, 0.0)
        if s is State.DE_BACKUP:
            return movement_command(-1.0, 0.0)
        return movement_command(0.0, 0.5 * math.pi * self._turn_dir)

