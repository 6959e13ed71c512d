"""The paper's controllers, PROXIMAL and SEEKER, and how to register your own.

Both are ordered lists of behaviours in the simplified subsumption architecture of
``arbiter.py`` (highest priority first; straight ahead when none is ready):

- ``proximal``: escape, colour_back_up, steer_away (the proximal response only);
- ``seeker``: the same plus colour_seek below steer_away (adds the distal response).

A new controller is an ordered list of behaviour classes registered by name. A behaviour
subclasses ``Behaviour`` (``arbiter.py``), is built per robot as ``cls(config, rng)`` and
has a ``name``, ``ready(percept)`` and ``act(percept) -> (forward, turn)``; the base's
defaults say it is never ``busy`` (mid-cycle: keeps control) nor ``blind`` (ignores the
percept while busy) and has no ``target``::

    from patchsort import Config, Simulation
    from patchsort.control.arbiter import Behaviour
    from patchsort.control.behaviours import ColourBackUp, Escape, SteerAway
    from patchsort.control.controllers import register_behaviours


    class Spin(Behaviour):
        \"\"\"Turn on the spot while another robot fills a third of the image.\"\"\"

        name = "spin"

        def __init__(self, config, rng):
            self.rng = rng

        def ready(self, percept):
            return percept.robot_fraction > 0.3

        def act(self, percept):
            return (0.0, 1.0)


    register_behaviours("timid", [Escape, Spin, ColourBackUp, SteerAway])
    config = Config.paper().with_overrides({"controller.name": "timid"})
    sim = Simulation(config, seed=1)
    sim.step(100)
    print(sim.behaviours())

For ``patchsort run --controller timid`` the registration must happen when patchsort starts:
a package of your own declares an entry point in the group ``patchsort.controllers`` whose
name is the controller's and whose value is the list of behaviour classes (or a
``Controller`` subclass), e.g. in its ``pyproject.toml``::

    [project.entry-points."patchsort.controllers"]
    timid = "my_robots:TIMID"      # TIMID = [Escape, Spin, ColourBackUp, SteerAway]

It is imported the first time its name is looked up; a plugin that fails to import, or
names something else, fails only that lookup (a ``ConfigError`` naming it).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from patchsort.config import Config
from patchsort.control.arbiter import Behaviour, Subsumption
from patchsort.control.base import ControllerFactory, register_controller
from patchsort.control.behaviours import ColourBackUp, ColourSeek, Escape, SteerAway, Straight

BehaviourClass = Callable[[Config, np.random.Generator], Behaviour]

#: the paper's common behaviours, highest priority first (table I)
PROXIMAL: tuple[BehaviourClass, ...] = (Escape, ColourBackUp, SteerAway)
#: PROXIMAL plus the distal response below it (table I)
SEEKER: tuple[BehaviourClass, ...] = (*PROXIMAL, ColourSeek)


def build_subsumption(layers: Sequence[BehaviourClass], config: Config,
                      rng: np.random.Generator,
                      default: BehaviourClass = Straight) -> Subsumption:
    """One robot's controller: each behaviour class built with the robot's generator."""
    return Subsumption([cls(config, rng) for cls in layers], default(config, rng))


def behaviour_factory(layers: Sequence[BehaviourClass],
                      default: BehaviourClass = Straight) -> ControllerFactory:
    """A controller factory that builds a subsumption of ``layers`` per robot.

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

    def factory(config: Config, rng: np.random.Generator) -> Subsumption:
        return build_subsumption(layers, config, rng, default)

    return factory


def register_behaviours(name: str, layers: Sequence[BehaviourClass], *,
                        default: BehaviourClass = Straight, replace: bool = False) -> None:
    """Register a controller made of ``layers`` (highest priority first) as ``name``.

    It is then selectable as ``controller.name = name`` in a config, or ``--controller
    name`` on the command line once the module that registers it is imported.
    """
    register_controller(name, behaviour_factory(layers, default), replace=replace)
