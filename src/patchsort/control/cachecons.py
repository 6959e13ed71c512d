"""``cachecons``: Cache Consensus (Vardy, Vorobyev & Banzhaf, Swarm Intelligence 2014).

Rebuilt from the authors' src/controllers/CacheConsController.java. Each robot keeps its own
cache point per colour, a place on the floor with the remembered size of the cluster there:

- every frame, a cache's remembered size grows to the size of a visible cluster that holds
  the cache point; the largest visible cluster of a colour becomes that colour's cache when
  larger than the remembered one (``cache_selection`` "relative"), but only if larger than
  every other colour's remembered cache within ``separation_distance`` (50 cm), which are
  then forgotten ("accept_larger");
- unladen, it picks up as ProbSeek does (the smallest kept cluster with probability
  (k1 / (k1 + size))^2), never from a cache cluster nor of a colour without a cache;
- laden, it homes on the carried colour's cache with VFH+ (HOMING), and when the held
  puck's cluster reaches the cache point pushes (1 step), backs up (5) and drives away from
  the cache for ``exile_steps`` (EXILE, 20);
- a puck of a colour with no cache is backed out of the pocket (SPIT_OUT, 10 steps).

What it reads: camera output for clusters (``control.clusters``, camera-only sizes) and a
pose for its cache points. The code's pose is ``SimAPS``, the simulator's true pose of the
body (an overhead localisation system on the real robots). Ours is dead reckoning of the
robot's own commands (``control.odometry.Odometry``): robot-side and camera-free; it drifts
when the robot pushes against something (figures in ``control.odometry``).

The code's other options are here (``controller.cachecons``): the selection rules
relative_forget, prob_relative, prob_absolute and the separation rules accept_isolated,
nullify_old, ignore. Not rebuilt: its preset caches (a constructor flag for the ECAL 2013
"informed" benchmark, with PRESET_ROW_HEIGHT, which the code reads but never uses). The
older CacheConsensusBehaviour.java (forked from HPMBehaviour) differs: no separation rule,
K2 = 5 (unused there too), SPIT_OUT_TIME 20, an optional decay of remembered sizes.

The skeleton shared with the other baselines (state timer, the commands of DE_PUSH and
DE_BACKUP) is ``control.states.StateMachine``; the table is here. Cache Consensus has no
random turn: EXILE follows the back-up.
"""

from __future__ import annotations

import math
from enum import StrEnum

import numpy as np

from patchsort.config import Config
from patchsort.control.base import Command
from patchsort.control.clusters import (
    Cluster,
    ExtremaSelector,
    Seen,
    deposit_prob,
    match_target,
    select_target,
)
from patchsort.control.odometry import Odometry
from patchsort.control.states import AHEAD, REVERSE, StateMachine
from patchsort.control.vfh import movement_command
from patchsort.percept import NO_FACTS, Percept, SensorFacts

Point = tuple[float, float]


class State(StrEnum):
    PU_SCAN = "pu_scan"
    PU_TARGET = "pu_target"
    HOMING = "homing"
    DE_PUSH = "de_push"
    DE_BACKUP = "de_backup"
    EXILE = "exile"
    SPIT_OUT = "spit_out"


class CacheConsController(StateMachine[State]):
    """The whole ``cachecons`` controller: the code's state machine, one per robot.

    Attributes:
        state: the current ``State`` (its value is the controller's ``behaviour``).
        caches: per colour, the cache point in the odometry frame (robot centre, cm) or None.
        remembered: per colour, the remembered size of the cache's cluster.
        odometry: the robot's dead-reckoned pose.
        goal: the puck steered at in PU_TARGET (camera frame).
        seen: this step's clusters, those of colours without a cache removed from ``kept``.
        pickups, deposits: entries into HOMING from PU_TARGET, and into DE_PUSH.
    """

    name = "cachecons"

    def __init__(self, config: Config, rng: np.random.Generator,
                 facts: SensorFacts = NO_FACTS) -> None:
        super().__init__(config, rng, State.PU_SCAN, turn_steps=None, facts=facts)
        p = config.controller.cachecons
        self.params = p
        self.odometry = Odometry(config)
        self.selector = ExtremaSelector(p.k1, p.k2, rng)
        n = len(config.pucks.colours)
        self.caches: list[Point | None] = [None] * n
        self.remembered: list[float] = [0.0] * n
        self.goal: Cluster | None = None
        self.seen = Seen([], [], None)
        self.last_carried: int | None = None
        self._last: Command = (0.0, 0.0)

    def act(self, percept: Percept | None) -> Command:
        """Dead-reckon the last command, refresh the caches from this frame, then the
        machine's step (``StateMachine.act``); its command is kept for the next step's
        dead reckoning."""
        frame = self.checked(percept)
        self.odometry.advance(self._last)
        self._check_forget()
        seen = self.view.see(frame)
        self.update_caches(seen)
        self.seen = seen.without({k for k, c in enumerate(self.caches) if c is None})
        self._last = super().act(frame)
        if self.seen.carrying is not None:
            self.last_carried = self.seen.carrying
        return self._last

    # ---- cache points ---------------------------------------------------------
    def cache_in_view(self, colour: int) -> Point | None:
        """The colour's cache point in the camera frame, or None without a cache."""
        c = self.caches[colour]
        if c is None:
            return None
        x, y = self.odometry.to_robot(*c)
        return (x - self.view.camera_x, y)

    def holds_cache(self, cluster: Cluster) -> bool:
        """Whether a puck of ``cluster`` lies near its colour's cache (``cachePointInCluster``)."""
        cp = self.cache_in_view(cluster.colour)
        return cp is not None and cluster.contains(*cp)

    def update_caches(self, seen: Seen) -> None:
        """Refresh remembered sizes, then adopt new caches (the code's per-frame pass over
        the unfiltered clusters)."""
        for k in range(len(self.caches)):
            found = [c for c in seen.raw_of(k) if self.holds_cache(c)]
            if found:
                self.remembered[k] = max(self.remembered[k], float(found[-1].size))
        for k in range(len(self.caches)):
            candidate = None
            for c in seen.raw_of(k):
                if candidate is None or c.size > candidate.size:
                    candidate = c
            if candidate is None or not self._selects(candidate):
                continue
            if self._separated(candidate):
                self._adopt(candidate)

    def _selects(self, c: Cluster) -> bool:
        """``checkCacheSelection``."""
        p = self.params
        rule = p.cache_selection
        if rule == "prob_absolute":
            return bool(self.rng.random() < deposit_prob(c.size, p.k_absolute))
        if rule == "prob_relative":
            diff = c.size - self.remembered[c.colour]
            return bool(self.rng.random() < deposit_prob(diff, p.k_relative))
        return c.size > self.remembered[c.colour]

    def _separated(self, c: Cluster) -> bool:
        """``checkCacheSeparation``; may forget other colours' caches near ``c``."""
        p = self.params
        near = []
        for k in range(len(self.caches)):
            cp = self.cache_in_view(k)
            if k != c.colour and cp is not None and \
                    math.hypot(c.x - cp[0], c.y - cp[1]) < p.separation_distance:
                near.append(k)
        rule = p.cache_separation
        if rule == "ignore":
            return True
        if rule == "accept_isolated":
            return not near
        if rule == "accept_larger" and any(c.size <= self.remembered[k] for k in near):
            return False
        for k in near:  # nullify_old, or accept_larger with the new one the largest
            self._forget(k)
        return True

    def _adopt(self, c: Cluster) -> None:
        """``initializeCache``: the cluster's centroid becomes the cache point."""
        self.caches[c.colour] = self.odometry.to_world(c.x + self.view.camera_x, c.y)
        self.remembered[c.colour] = float(c.size)

    def _forget(self, k: int) -> None:
        self.caches[k] = None
        self.remembered[k] = 0.0

    def _check_forget(self) -> None:
        p = self.params
        if p.cache_selection == "relative_forget" and self.rng.random() < p.forget_probability:
            for k in range(len(self.caches)):
                self._forget(k)

    # ---- the state machine ----------------------------------------------------
    def _transition(self, percept: Percept) -> None:
        p = self.params
        seen = self.seen
        carrying = seen.carrying
        if carrying is not None and self.caches[carrying] is None:
            self._enter(State.SPIT_OUT)  # re-entered every step while it holds the puck
            return
        s = self.state
        if s is State.PU_SCAN:
            if carrying is not None:
                self._enter(State.HOMING)
                return
            goal = select_target(self.selector, self.view, seen, largest=False, isolate=True)
            if goal is not None and self.caches[goal.colour] is not None \
                    and not self.holds_cache(goal):
                self.goal = goal
                self._enter(State.PU_TARGET)
        elif s is State.PU_TARGET:
            if carrying is not None:
                self.pickups += 1
                self._enter(State.HOMING)
                return
            assert self.goal is not None
            self.goal = match_target(self.view, seen, self.goal, p.prediction_distance)
            if self.goal is None or self.caches[self.goal.colour] is None \
                    or self.holds_cache(self.goal) or self._steps > p.pick_up_steps:
                self._enter(State.PU_SCAN)
        elif s is State.HOMING:
            carried = seen.carried
            if carrying is None:
                self._enter(State.PU_SCAN)
            elif carried is not None and self.holds_cache(carried):
                self.deposits += 1
                self._enter(State.DE_PUSH)
        elif s is State.DE_PUSH:
            if self._steps >= p.push_in_steps:
                self._enter(State.DE_BACKUP)
        elif s is State.DE_BACKUP:
            if self._steps >= p.backup_steps:
                self._enter(State.EXILE if self._last_cache() is not None else State.PU_SCAN)
        elif s is State.EXILE:
            if self._steps >= p.exile_steps or self._last_cache() is None:
                self._enter(State.PU_SCAN)
        elif self._steps >= p.spit_out_steps:
            self._enter(State.PU_SCAN)

    def _last_cache(self) -> Point | None:
        k = self.last_carried
        return None if k is None else self.caches[k]

    def _movement(self, percept: Percept) -> Command:
        p = self.params
        seen = self.seen
        s = self.state
        if s is State.PU_SCAN:
            noise = p.wander_sd * float(self.rng.standard_normal())
            return self.nav.steer(percept, noise, p.ignore_pucks)
        if s is State.PU_TARGET:
            assert self.goal is not None
            return movement_command(1.0, self.goal.bearing)
        if s is State.HOMING:
            assert seen.carrying is not None
            return self.nav.steer(percept, self._angle_to(seen.carrying), p.ignore_pucks,
                                  ignore_colour=seen.carrying)
        if s is State.DE_PUSH:
            return AHEAD
        if s is State.DE_BACKUP:
            return REVERSE
        if s is State.EXILE:
            assert self.last_carried is not None
            away = math.remainder(self._angle_to(self.last_carried) + math.pi, math.tau)
            return self.nav.steer(percept, away, p.ignore_pucks)
        noise = p.wander_sd * float(self.rng.standard_normal())
        return movement_command(-1.0, noise)

    def _angle_to(self, colour: int) -> float:
        """Bearing of the colour's cache point from the camera (``Pose.getAngleFromTo``)."""
        cp = self.cache_in_view(colour)
        assert cp is not None
        return math.atan2(cp[1], cp[0])

