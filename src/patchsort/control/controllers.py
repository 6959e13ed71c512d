"""The paper's controllers, PROXIMAL and SEEKER, and how to register your own.

Both are ordered lists of behaviours in the simplified subsumption architecture of
``arbiter.py`` (highest priority first; straight ahead when none is ready):

- ``proximal``: escape, colour_back_up, steer_away (the proximal response only);
- ``seeker``: the same plus colour_seek below steer_away (adds the distal response).

A new controller is an ordered list of behaviour classes registered by name. A behaviour
class is built per robot as ``cls(config, rng)`` and has a ``name``, a ``busy`` property
(mid-cycle: keeps control), ``ready(percept)`` and ``act(percept) -> (forward, turn)``::

    from patchsort import Config, Simulation
    from patchsort.control.behaviours import ColourBackUp, Escape, SteerAway
    from patchsort.control.controllers import register_behaviours


    class Spin:
        \"\"\"Turn on the spot while another robot fills a third of the image.\"\"\"

        name = "spin"
        busy = False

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
name is the controller's and whose value is the list of behaviour classes, e.g. in its
``pyproject.toml``::

    [project.entry-points."patchsort.controllers"]
    timid = "my_robots:TIMID"      # TIMID = [Escape, Spin, ColourBackUp, SteerAway]
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from importlib.metadata import entry_points

import numpy as np

from patchsort.config import Config
from patchsort.control.arbiter import Behaviour, Subsumption
from patchsort.control.base import register_controller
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


def register_behaviours(name: str, layers: Sequence[BehaviourClass], *,
                        default: BehaviourClass = Straight, replace: bool = False) -> None:
    """Register a controller made of ``layers`` (highest priority first) as ``name``.

    It is then selectable as ``controller.name = name`` in a config, or ``--controller
    name`` on the command line once the module that registers it is imported.
    """
    layers = tuple(layers)

    def factory(config: Config, rng: np.random.Generator) -> Subsumption:
        return build_subsumption(layers, config, rng, default)

    register_controller(name, factory, replace=replace)


def load_entry_points(group: str = "patchsort.controllers") -> list[str]:
    """Register every controller that installed packages declare in ``group``.

    Each entry point's name is the controller's name and its value a sequence of behaviour
    classes (highest priority first). Returns the names registered.
    """
    names = []
    for ep in entry_points(group=group):
        layers = ep.load()
        if not isinstance(layers, Sequence) or not layers:
            raise TypeError(f"entry point {ep.name!r} in {group}: expected a list of "
                            f"behaviour classes, got {type(layers).__name__}")
        register_behaviours(ep.name, layers, replace=True)
        names.append(ep.name)
    return names


register_behaviours("proximal", PROXIMAL)
register_behaviours("seeker", SEEKER)
load_entry_points()
