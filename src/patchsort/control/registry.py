"""The registry of controllers: the names users select (``controller.name``,
``--controller``) and what builds each one.

The registry is lazy. A built-in controller is one line of ``BUILTINS``: its name and the
``"module:attr"`` of what builds it, imported only when the name is looked up. What it
names is a ``Controller`` subclass (built per robot as ``cls(config, rng)``), a factory
function of the same signature, or a non-empty sequence of ``Behaviour`` classes, highest
priority first, which becomes a subsumption controller. Installed packages add controllers
the same way through entry points in the group ``patchsort.controllers``, found on the
first lookup: a plugin that takes a built-in's name replaces it with a warning, and a
plugin that does not load fails only its own lookup, with a ``ConfigError`` naming it.

The registry sits above the interface: ``base.py`` (``Controller``) and ``controllers.py``
(the paper's behaviour lists) never import it, so naming a controller here creates no
import circle.

A new controller is an ordered list of behaviour classes registered by name. A behaviour
subclasses ``Behaviour`` (``arbiter.py``), is built per robot as ``cls(config, rng)`` and
has a ``name``, ``ready(percept)`` and ``act(percept) -> (forward, turn)``; the base's
defaults say it is never ``busy`` (mid-cycle: keeps control) nor ``blind`` (ignores the
percept while busy) and has no ``target``::

    from patchsort import Config, Simulation
    from patchsort.control.arbiter import Behaviour
    from patchsort.control.behaviours import ColourBackUp, Escape, SteerAway
    from patchsort.control.registry import register_behaviours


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

import importlib
import importlib.metadata
import inspect
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial

import numpy as np

from patchsort.config import Config, ConfigError
from patchsort.control.arbiter import Behaviour
from patchsort.control.base import Controller, ControllerFactory, build_with_facts
from patchsort.control.behaviours import Straight
from patchsort.control.controllers import BehaviourClass, behaviour_factory
from patchsort.percept import NO_FACTS, SensorFacts

#: the entry point group installed packages declare their controllers in
ENTRY_POINT_GROUP = "patchsort.controllers"

#: built-in controllers: name -> "module:attr" of a Controller class or a behaviour list
BUILTINS: dict[str, str] = {
    "proximal": "patchsort.control.controllers:PROXIMAL",
    "seeker": "patchsort.control.controllers:SEEKER",
    "wander": "patchsort.control.wander:Wander",
    "bhd": "patchsort.control.bhd:BHDController",
    "probseek": "patchsort.control.probseek:ProbSeekController",
    "cachecons": "patchsort.control.cachecons:CacheConsController",
}


@dataclass
class _Pending:
    """A registered name whose target is not imported yet: a built-in or a plugin."""

    source: str  # "module:attr", as BUILTINS or the entry point gives it
    plugin: bool
    load: Callable[[], object]


def _import(source: str) -> object:
    """The object ``"module:attr"`` names."""
    module, _, attr = source.partition(":")
    return getattr(importlib.import_module(module), attr)


_REGISTRY: dict[str, ControllerFactory | _Pending] | None = None


def _registry() -> dict[str, ControllerFactory | _Pending]:
    """The registry, filled with the built-ins and the plugins' names on first use."""
    global _REGISTRY
    if _REGISTRY is None:
        reg: dict[str, ControllerFactory | _Pending] = {
            name: _Pending(source, False, partial(_import, source))
            for name, source in BUILTINS.items()}
        for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
            if ep.name in BUILTINS:
                warnings.warn(f"controller plugin {ep.name!r} ({ep.value}) replaces the "
                              f"built-in controller of that name", stacklevel=3)
            reg[ep.name] = _Pending(ep.value, True, ep.load)
        _REGISTRY = reg
    return _REGISTRY


def register_controller(name: str, factory: ControllerFactory, *, replace: bool = False) -> None:
    """Make a controller selectable by name (``controller.name`` or ``--controller``).

    Args:
        name: the name users select it by.
        factory: called once per robot as ``factory(config, rng)``, or as
            ``factory(config, rng, facts=...)`` when it declares a ``facts`` parameter
            (the camera's ``SensorFacts``).
        replace: allow replacing an existing registration.
    """
    reg = _registry()
    if name in reg and not replace:
        raise ValueError(f"a controller named {name!r} is already registered")
    reg[name] = factory


def register_behaviours(name: str, layers: Sequence[BehaviourClass], *,
                        default: BehaviourClass = Straight, replace: bool = False) -> None:
    """Register a controller made of ``layers`` (highest priority first) as ``name``.

    It is then selectable as ``controller.name = name`` in a config, or ``--controller
    name`` on the command line once the module that registers it is imported.
    """
    register_controller(name, behaviour_factory(layers, default), replace=replace)


def controller_names() -> list[str]:
    """Every registered name, built-ins and plugins (loaded or not, broken or not)."""
    return sorted(_registry())


def controller_factory(name: str) -> ControllerFactory:
    """What builds the controller ``name`` (importing it on its first lookup).

    Raises:
        ConfigError: no controller has that name, or its module does not load or does not
            hold a controller (the message names the plugin or module).
    """
    reg = _registry()
    if name not in reg:
        raise ConfigError(f"controller.name: {name!r} is not a registered controller "
                          f"(choose from {', '.join(sorted(reg))})")
    entry = reg[name]
    if isinstance(entry, _Pending):
        entry = reg[name] = _factory_of(name, entry)
    return entry


def make_controller(config: Config, rng: np.random.Generator,
                    facts: SensorFacts = NO_FACTS) -> Controller:
    """A new controller of the configured kind for one robot.

    Args:
        config: the trial's config, as the user gave it.
        rng: the robot's generator.
        facts: what the camera derives for the controllers (``SensorFacts``: tau_match,
            the lone-puck areas), passed to a factory that declares a ``facts`` parameter
            (``base.build_with_facts``); the simulation passes
            ``patchsort.simulation.controller_facts(config)``. Without them the config must
            set what the controller reads (``controller.colour_back_up.tau_match``, ...).
    """
    name = config.controller.name
    ctl = build_with_facts(controller_factory(name), config, rng, facts)
    if not isinstance(ctl, Controller):
        raise ConfigError(f"controller.name: {name!r} built a {type(ctl).__name__}, not a "
                          "patchsort.control.base.Controller")
    return ctl


def _factory_of(name: str, entry: _Pending) -> ControllerFactory:
    """Import a pending registration and turn what it names into a factory."""
    what = f"plugin {entry.source!r} (entry point {name!r} in {ENTRY_POINT_GROUP})" \
        if entry.plugin else f"built-in {entry.source!r}"
    try:
        target = entry.load()
    except Exception as err:  # any import-time failure of that module is its own fault
        raise ConfigError(f"controller.name: {name!r}: {what} failed to load: "
                          f"{type(err).__name__}: {err}") from err
    if isinstance(target, type) and issubclass(target, Controller) or inspect.isfunction(target):
        return target  # type: ignore[return-value]  # a function's result is checked when built
    if (isinstance(target, Sequence) and not isinstance(target, str) and target
            and all(isinstance(c, type) and issubclass(c, Behaviour) for c in target)):
        return behaviour_factory(target)
    raise ConfigError(f"controller.name: {name!r}: {what} is a {type(target).__name__}; "
                      "expected a Controller subclass, a factory function or a list of "
                      "Behaviour classes")
