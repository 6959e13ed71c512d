"""The controller interface: what the simulation and its observers ask of a controller.

A controller maps one robot's percept to a drive command ``(forward, turn)``, both in
[-1, 1] (full command: about 20 cm/s forward, about 1.46 rad/s turning; positive turn is
counter-clockwise, to the left). Each robot has its own controller instance and its own
random generator, derived from the trial seed.

Observers (outputs, views, the damage report) read a controller through two properties and
nothing else: ``behaviour``, the name of what is in control after the last step (the
paper's controllers: the behaviour in control; the code's state-machine baselines: their
state, e.g. "push", "backup", "turn"), and ``counters``, the cycles and events it has
counted (``Counters``: escapes, deposits, turns, pickups). That is the whole of what they
may rely on; a controller's other attributes are its own.

What a controller knows of its camera beyond the frames, the facts the simulation derives
from the camera model once per trial (colour_back_up's tau_match, the lone-puck blob areas),
reaches it as a ``SensorFacts`` when it is built: a controller class or factory that declares
a parameter named ``facts`` is built as ``factory(config, rng, facts=...)``, any other as
``factory(config, rng)`` (``build_with_facts``), so controllers written before facts existed
are built as they always were. The config a controller reads is the user's, unchanged.

Controllers are selected by name through ``control.registry``, which this module does not
import: the interface comes first, the registry builds on it.
"""

from __future__ import annotations

import inspect
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar

import numpy as np

from patchsort.config import Config
from patchsort.percept import Blob, Percept, SensorFacts

T = TypeVar("T")

Command = tuple[float, float]


@dataclass(frozen=True, slots=True)
class Counters:
    """What a controller has counted since it was built: cycles begun and events done.

    Observers tell one cycle from the next by these (two escapes in a row are two episodes
    of the damage report) and report them; each count only grows. A controller counts the
    events it has and leaves the others at 0.

    Attributes:
        escapes: escape cycles begun (paper II-A-1: the trigger with probability tau_e).
        deposits: deposit cycles begun: colour_back_up's (paper II-A-2), or the baselines'
            pushes of a carried puck into a cluster (entries into their PUSH state).
        turns: colour_back_up's turning cycles begun (a turn away from a cluster of another
            colour, paper II-A-2); not the baselines' TURN state, which follows every push.
        pickups: pucks the baselines picked up on purpose (probseek, cachecons: a target
            state that ended laden).
    """

    escapes: int = 0
    deposits: int = 0
    turns: int = 0
    pickups: int = 0

    def __add__(self, other: Counters) -> Counters:
        """Field by field: a subsumption controller's counts are its layers' sum."""
        return Counters(self.escapes + other.escapes, self.deposits + other.deposits,
                        self.turns + other.turns, self.pickups + other.pickups)


class Controller(ABC):
    """What the simulation asks of a robot's controller (subclass it).

    A subclass defines ``act`` and ``behaviour``; ``counters`` defaults to all zeros.
    """

    #: whether ``act`` ever reads the percept (if no controller does, no camera is rendered)
    needs_percept: bool = True

    @property
    @abstractmethod
    def behaviour(self) -> str:
        """Name of what is in control after the last ``act``: the active behaviour of a
        subsumption controller, a state machine's state (outputs, views and the damage
        report show it; ``final_state.json``'s ``behaviour``)."""

    @property
    def counters(self) -> Counters:
        """The cycles and events counted since the controller was built (none by default)."""
        return Counters()

    @abstractmethod
    def act(self, percept: Percept | None) -> Command:
        """The drive command for this control step (``percept`` is None when
        ``wants_percept()`` was False)."""

    #: set True to be given ``Percept.local_map`` (see ``wants_local_map``)
    needs_local_map: bool = False
    #: whether it counts pucks in blobs: the simulation then measures the lone-puck blob
    #: area by range and passes it as ``SensorFacts.puck_area_by_range``
    needs_puck_area: bool = False

    def wants_percept(self) -> bool:
        """Whether the next ``act`` reads its percept; False lets the simulation skip this
        robot's frame. The default: whenever the controller reads percepts at all."""
        return self.needs_percept

    @property
    def target(self) -> Blob | None:
        """The blob the robot steers to now, if any (views draw it); None by default."""
        return None


def wants_local_map(controller: Controller) -> bool:
    """Whether ``controller`` reads ``Percept.local_map`` (its ``needs_local_map``; a
    subsumption controller sets it from its layers). Vision builds local maps only when
    some controller does, so the paper's runs are unchanged and no slower."""
    return controller.needs_local_map


#: what builds one robot's controller: ``factory(config, rng)`` (a ``Controller``
#: subclass is one), given ``facts=`` too when it declares that parameter (declare it with a
#: default, ``facts: SensorFacts = NO_FACTS``); the registry (``control.registry``) maps
#: names to these
ControllerFactory = Callable[[Config, np.random.Generator], Controller]


def takes_facts(factory: Callable[..., object]) -> bool:
    """Whether ``factory`` (a controller or behaviour class, or a factory function) declares
    a parameter named ``facts`` that can be passed by keyword.

    The name is the whole contract: a callable without it keeps the two-argument form
    ``(config, rng)`` every controller and behaviour had before facts existed (a plugin of
    then needs no change), and a ``**kwargs`` does not count, so nothing is passed to a
    callable that did not ask for it.
    """
    try:
        parameter = inspect.signature(factory).parameters.get("facts")
    except (TypeError, ValueError):  # a builtin or C callable without a signature
        return False
    return parameter is not None and parameter.kind in (inspect.Parameter.POSITIONAL_OR_KEYWORD,
                                                         inspect.Parameter.KEYWORD_ONLY)


def build_with_facts(factory: Callable[..., T], config: Config, rng: np.random.Generator,
                     facts: SensorFacts) -> T:
    """``factory(config, rng, facts=facts)`` if it takes facts (``takes_facts``), else
    ``factory(config, rng)``: how the registry builds controllers and a subsumption its
    behaviours."""
    if takes_facts(factory):
        return factory(config, rng, facts=facts)
    return factory(config, rng)
