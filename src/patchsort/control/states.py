"""The skeleton the code's state-machine baselines share (bhd, probseek, cachecons).

The authors' BHDController, ProbSeekController and CacheConsController (src/controllers/)
are each one state machine, and they share a skeleton that this base carries so that their
modules hold only what differs:

- a control step is the transition table on this frame, then the movement of the state it
  leads to, with a count of the steps spent in the current state (the code's state timer,
  which the timed states compare with their ``*_TIME`` constants);
- every step reads the frame (these controllers never skip one), so a step without a percept
  is an error, raised as such rather than asserted (``python -O`` strips asserts);
- the random turn (``initiateRandomTurn``): on the spot toward the freer half of the local
  map, for a uniform number of steps;
- the end of a deposit: PUSH on for a step, BACKUP, then (bhd, probseek) TURN, whose
  commands are ``AHEAD``, ``REVERSE`` and ``StateMachine.spin``.

The transition tables themselves stay written out in each controller, state by state, as
the Java has them: a reader holds ``_transition`` against the code's ``switch``. Observers
see a machine through the controller contract: its ``behaviour`` is its state's name
("push", "backup", ...), its ``counters`` its pushes (``deposits``) and pick-ups.
"""

from __future__ import annotations

import math
from abc import abstractmethod
from enum import StrEnum
from typing import Generic, TypeVar

import numpy as np

from patchsort.config import Config
from patchsort.control.base import Command, Controller, Counters
from patchsort.control.clusters import ClusterView
from patchsort.control.navigation import Navigator
from patchsort.control.vfh import movement_command
from patchsort.percept import NO_FACTS, Percept, SensorFacts

#: a controller's states: an enum whose values are the names observers are shown
S = TypeVar("S", bound=StrEnum)

#: straight on at full speed (the code's ``MovementCommand(1, 0)``: FORWARD, PUSH)
AHEAD: Command = movement_command(1.0, 0.0)
#: straight back at full speed (``MovementCommand(-1, 0)``: BACKUP)
REVERSE: Command = movement_command(-1.0, 0.0)


class StateMachine(Controller, Generic[S]):
    """One robot's state machine: the shared steps of the code's baseline controllers.

    A subclass names its states in a ``StrEnum``, writes out ``_transition`` (the table:
    which state follows on this frame) and ``_movement`` (the command of the state it is
    in), and counts its pushes in ``deposits`` and its pick-ups in ``pickups``.

    Args:
        config: the robot's config.
        rng: the robot's generator, shared by everything the controller draws.
        initial: the state it starts in.
        turn_steps: (min, max) steps of the random turn, both included; None for a machine
            without one (cachecons).
        facts: the camera's facts (``SensorFacts``): the lone-puck blob areas by range its
            cluster view counts pucks by, unless the config sets them.

    Attributes:
        state: the current state.
        deposits: pushes begun (entries into the PUSH state).
        pickups: pucks picked up on purpose (a target state that ended laden).
    """

    #: the name it is registered by (error messages)
    name: str = "state_machine"
    #: they steer with VFH+ on the local map
    needs_local_map = True
    #: they count pucks in blobs: the simulation measures the lone-puck areas for them
    #: (``SensorFacts.puck_area_by_range``)
    needs_puck_area = True

    def __init__(self, config: Config, rng: np.random.Generator, initial: S,
                 turn_steps: tuple[int, int] | None, *,
                 facts: SensorFacts = NO_FACTS) -> None:
        self.rng = rng
        self.view = ClusterView(config, facts)
        self.nav = Navigator(config)
        self.state: S = initial
        self.deposits = 0
        self.pickups = 0
        self._steps = 0  # control steps in the current state (the code's state timer)
        self._turn_range = turn_steps
        self._turn_steps = 0  # length of the turn under way
        self._turn_dir = 1

    @property
    def behaviour(self) -> str:
        """The current state's name ("push", "backup", ...): what views, outputs and the
        damage report show."""
        return self.state.value

    @property
    def counters(self) -> Counters:
        """Pushes into a cluster begun (``deposits``) and purposeful pick-ups (``pickups``)."""
        return Counters(deposits=self.deposits, pickups=self.pickups)

    def act(self, percept: Percept | None) -> Command:
        """One control step: the transition on this frame, then the new state's command.

        Raises:
            TypeError: ``percept`` is None (these controllers read every frame, and their
                ``wants_percept()`` says so).
        """
        frame = self.checked(percept)
        self._transition(frame)
        self._steps += 1
        return self._movement(frame)

    def checked(self, percept: Percept | None) -> Percept:
        """``percept``, or a ``TypeError`` naming the controller when there is none."""
        if percept is None:
            raise TypeError(f"the {self.name} controller reads every frame: act() needs a "
                            "percept on every step (its wants_percept() is always True)")
        return percept

    @abstractmethod
    def _transition(self, percept: Percept) -> None:
        """The table: enter the state that follows the current one on this frame, if any."""

    @abstractmethod
    def _movement(self, percept: Percept) -> Command:
        """The command of the current state (after this step's transition)."""

    def _enter(self, state: S) -> None:
        """Make ``state`` current and restart the state timer."""
        self.state = state
        self._steps = 0

    def _start_turn(self, percept: Percept, turn: S) -> None:
        """``initiateRandomTurn``: enter ``turn``, toward the freer side of the local map,
        for a uniform number of steps in ``turn_steps`` (one draw)."""
        if self._turn_range is None:
            raise RuntimeError(f"the {self.name} controller has no random turn")
        self._enter(turn)
        self._turn_dir = self.nav.freer_side(percept)
        low, high = self._turn_range
        self._turn_steps = int(self.rng.integers(low, high + 1))

    def _turned(self) -> bool:
        """Whether the turn under way has run its drawn number of steps."""
        return self._steps >= self._turn_steps

    def spin(self) -> Command:
        """The turn's command: on the spot toward the chosen side (``MovementCommand(0,
        +-pi/2)``)."""
        return movement_command(0.0, 0.5 * math.pi * self._turn_dir)
