"""The paper's simplified subsumption architecture (section II; SPEC 3).

A controller is an ordered list of behaviours, highest priority first. Each control step
the arbiter first lets the behaviour that acted last finish its cycle: a behaviour that is
mid-cycle (``busy``) keeps control. Otherwise it asks the behaviours in priority order
whether they are ready; the first that is takes control, and the ones below it are not
evaluated at all that step, so they make no random draws and keep no state of that frame.
If none is ready, a default behaviour (``straight``) drives the robot.

Every behaviour subclasses ``Behaviour``, whose defaults (not ``busy``, not ``blind``, no
``target``) suit one that decides afresh every step. A behaviour that keeps control may
declare itself ``blind``: its next ``act`` does not read the percept (a timed cycle
replaying planned commands). The controller then says it does not want a percept
(``wants_percept``), and the simulation skips that robot's frame, which changes nothing the
robot does.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import cast

from patchsort.control.base import Command, Controller, Counters
from patchsort.percept import Blob, Percept


class Behaviour(ABC):
    """One layer of a subsumption controller: the base every behaviour subclasses.

    A behaviour is built per robot as ``cls(config, rng)`` and reads only the percepts it is
    given and its own generator ``rng`` (the robot's, shared by its behaviours). A subclass
    sets ``name`` and defines ``ready`` and ``act``; the defaults below suit a behaviour that
    decides afresh every step.
    """

    #: the name shown in outputs (``final_state.json``, snapshots, viewers)
    name: str = "behaviour"
    #: the blob the behaviour steers to, if it has one (colour_seek; views draw it)
    target: Blob | None = None
    #: whether the behaviour reads ``Percept.local_map`` (VFH+ steering)
    needs_local_map: bool = False

    @property
    def busy(self) -> bool:
        """Whether the behaviour is mid-cycle and keeps control on the next step."""
        return False

    @property
    def blind(self) -> bool:
        """Whether the next ``act`` of this busy behaviour ignores its percept (a timed cycle
        replaying planned commands): the robot's frame is then not rendered and ``act`` gets
        None. A subclass whose ``act`` reads the percept while busy leaves it False."""
        return False

    @property
    def counters(self) -> Counters:
        """The cycles this behaviour has begun (``Counters``; none by default): its
        controller reports the sum over its layers."""
        return Counters()

    @abstractmethod
    def ready(self, percept: Percept) -> bool:
        """Whether the behaviour takes control now (may draw from the generator)."""

    @abstractmethod
    def act(self, percept: Percept) -> Command:
        """The command of this step; called only on the behaviour in control."""


class Subsumption(Controller):
    """A controller made of prioritised behaviours.

    Args:
        layers: behaviours, highest priority first.
        default: what drives when no layer is ready (the paper: straight ahead).
    """

    def __init__(self, layers: Sequence[Behaviour], default: Behaviour) -> None:
        self.layers: tuple[Behaviour, ...] = tuple(layers)
        self.default = default
        self._current: Behaviour | None = None
        self.needs_local_map = any(b.needs_local_map for b in (*self.layers, default))

    @property
    def behaviour(self) -> str:
        """Name of the behaviour that produced the last command ("none" before the first)."""
        return "none" if self._current is None else self._current.name

    @property
    def target(self) -> Blob | None:
        """The blob the robot steers to, if the behaviour in control has one (colour_seek)."""
        return None if self._current is None else self._current.target

    @property
    def counters(self) -> Counters:
        """The cycles the layers (and the default) have begun, summed."""
        total = self.default.counters
        for b in self.layers:
            total += b.counters
        return total

    def layer(self, name: str) -> Behaviour:
        """The behaviour called ``name`` (``KeyError`` if the controller has none)."""
        for b in (*self.layers, self.default):
            if b.name == name:
                return b
        raise KeyError(name)

    def wants_percept(self) -> bool:
        """Whether the next ``act`` reads its percept: not while a blind behaviour is busy."""
        cur = self._current
        return not (cur is not None and cur.busy and cur.blind)

    def act(self, percept: Percept | None) -> Command:
        """Arbitrate, then run one step of the behaviour in control (``percept`` may be None
        only when ``wants_percept()`` is False)."""
        if percept is None and self.wants_percept():
            raise TypeError("a subsumption controller needs a percept on this step")
        self._current = self._select(percept)
        # None reaches only a busy blind behaviour, which does not read it
        forward, turn = self._current.act(cast(Percept, percept))
        return (_clip(forward), _clip(turn))

    def _select(self, percept: Percept | None) -> Behaviour:
        if self._current is not None and self._current.busy:
            return self._current
        assert percept is not None, "only a busy blind behaviour goes without a percept"
        for b in self.layers:
            if b.ready(percept):
                return b
        return self.default


def _clip(x: float) -> float:
    return float(min(1.0, max(-1.0, x)))
