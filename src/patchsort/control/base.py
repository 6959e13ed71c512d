"""The controller interface: what the simulation and its observers ask of a controller.

A controller maps one robot's percept to a drive command ``(forward, turn)``, both in
[-1, 1] (full command: about 20 cm/s forward, about 1.46 rad/s turning; positive turn is
counter-clockwise, to the left). Each robot has its own controller instance and its own
random generator, derived from the trial seed.

Controllers are selected by name through ``control.registry``, which this module does not
import: the interface comes first, the registry builds on it.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable

import numpy as np

from patchsort.config import Config
from patchsort.percept import Blob, Percept

Command = tuple[float, float]


class Controller(ABC):
    """What the simulation asks of a robot's controller (subclass it)."""

    #: whether ``act`` ever reads the percept (if no controller does, no camera is rendered)
    needs_percept: bool = True

    @property
    @abstractmethod
    def behaviour(self) -> str:
        """Name of the behaviour in control after the last ``act`` (for outputs and views)."""

    @abstractmethod
    def act(self, percept: Percept | None) -> Command:
        """The drive command for this control step (``percept`` is None when
        ``wants_percept()`` was False)."""

    #: set True to be given ``Percept.local_map`` (see ``wants_local_map``)
    needs_local_map: bool = False
    #: whether it counts pucks in blobs: the simulation then fills in
    #: ``controller.clusters.area_by_range`` (the lone-puck blob area by range)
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
#: subclass is one); the registry (``control.registry``) maps names to these
ControllerFactory = Callable[[Config, np.random.Generator], Controller]
