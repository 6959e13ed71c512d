"""The paper's controllers, PROXIMAL and SEEKER, and the factory any behaviour list builds.

Both are ordered lists of behaviours in the simplified subsumption architecture of
``arbiter.py`` (highest priority first; straight ahead when none is ready):

- ``proximal``: escape, colour_back_up, steer_away (the proximal response only);
- ``seeker``: the same plus colour_seek below steer_away (adds the distal response).

A controller of your own is an ordered list of behaviour classes too: ``behaviour_factory``
turns one into what builds a subsumption controller per robot, and
``control.registry.register_behaviours`` makes it selectable by name (the registry's module
docstring has a worked example). This module names no registry: the registry imports it,
never the other way round.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from patchsort.config import Config, ControllerParams
from patchsort.control.arbiter import Behaviour, Subsumption
from patchsort.control.base import ControllerFactory, build_with_facts
from patchsort.control.behaviours import ColourBackUp, ColourSeek, Escape, SteerAway, Straight
from patchsort.percept import NO_FACTS, SensorFacts

BehaviourClass = Callable[[Config, np.random.Generator], Behaviour]

#: the paper's common behaviours, highest priority first (table I)
PROXIMAL: tuple[BehaviourClass, ...] = (Escape, ColourBackUp, SteerAway)
#: PROXIMAL plus the distal response below it (table I)
SEEKER: tuple[BehaviourClass, ...] = (*PROXIMAL, ColourSeek)


def build_subsumption(layers: Sequence[BehaviourClass], config: Config,
                      rng: np.random.Generator,
                      default: BehaviourClass = Straight,
                      facts: SensorFacts = NO_FACTS) -> Subsumption:
    """One robot's controller: each behaviour class built with the robot's generator, and
    with the camera's ``facts`` if it takes them (``base.build_with_facts``: colour_back_up
    and colour_seek do; a behaviour of the two-argument form ``cls(config, rng)`` is built so)."""
    return Subsumption([build_with_facts(cls, config, rng, facts) for cls in layers],
                       build_with_facts(default, config, rng, facts))


def behaviour_factory(layers: Sequence[BehaviourClass],
                      default: BehaviourClass = Straight,
                      params: type[ControllerParams] | None = None) -> ControllerFactory:
    """A controller factory that builds a subsumption of ``layers`` per robot.

    ``params``, the model of the controller's parameters (``ControllerParams``), becomes the
    factory's ``Params`` attribute, which is how an entry point that names the factory
    declares them (the registry reads it).

    Raises:
        TypeError: ``layers`` is empty or holds something that is not a ``Behaviour``
            subclass.
    """
    layers = tuple(layers)
    bad = [c for c in (*layers, default) if not (isinstance(c, type)
                                                 and issubclass(c, Behaviour))]
    if not layers or bad:
        raise TypeError("a controller needs a non-empty list of Behaviour subclasses "
                        f"(patchsort.control.arbiter.Behaviour), got {bad or 'none'}")

    def factory(config: Config, rng: np.random.Generator,
                facts: SensorFacts = NO_FACTS) -> Subsumption:
        return build_subsumption(layers, config, rng, default, facts)

    if params is not None:
        factory.Params = params  # type: ignore[attr-defined]
    return factory
