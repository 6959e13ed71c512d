"""The controller interface and the registry of controllers by name.

A controller maps one robot's percept to a drive command ``(forward, turn)``, both in
[-1, 1] (full command: about 20 cm/s forward, about 1.46 rad/s turning; positive turn is
counter-clockwise, to the left). Each robot has its own controller instance and its own
random generator, derived from the trial seed.

The registry is lazy. A built-in controller is one line of ``BUILTINS``: its name and the
``"module:attr"`` of what builds it, imported only when the name is looked up. What it
names is a ``Controller`` subclass (built per robot as ``cls(config, rng)``), a factory
function of the same signature, or a non-empty sequence of ``Behaviour`` classes, highest
priority first, which becomes a subsumption controller. Installed packages add controllers
the same way through entry points in the group ``patchsort.controllers``, found on the
first lookup: a plugin that takes a built-in's name replaces it with a warning, and a
plugin that does not load fails only its own lookup, with a ``ConfigError`` naming it.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import inspect
import warnings
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial

import numpy as np

from patchsort.config import Config, ConfigError
from patchsort.percept import Blob, Percept

Command = tuple[float, float]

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


ControllerFactory = Callable[[Config, np.random.Generator], Controller]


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
        factory: called once per robot as ``factory(config, rng)``.
        replace: allow replacing an existing registration.
    """
    reg = _registry()
    if name in reg and not replace:
        raise ValueError(f"a controller named {name!r} is already registered")
    reg[name] = factory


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


def make_controller(config: Config, rng: np.random.Generator) -> Controller:
    """A new controller of the configured kind for one robot.

    ``config`` must hold the thresholds the camera derives (``tau_match``): the simulation
    passes ``patchsort.simulation.controller_config(config)``.
    """
    name = config.controller.name
    ctl = controller_factory(name)(config, rng)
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
    from patchsort.control.arbiter import Behaviour

    if (isinstance(target, Sequence) and not isinstance(target, str) and target
            and all(isinstance(c, type) and issubclass(c, Behaviour) for c in target)):
        from patchsort.control.controllers import behaviour_factory

        return behaviour_factory(target)
    raise ConfigError(f"controller.name: {name!r}: {what} is a {type(target).__name__}; "
                      "expected a Controller subclass, a factory function or a list of "
                      "Behaviour classes")
