"""The controller interface and the registry of controllers by name.

A controller maps one robot's percept to a drive command ``(forward, turn)``, both in
[-1, 1] (full command: about 20 cm/s forward, about 1.46 rad/s turning; positive turn is
counter-clockwise, to the left). Each robot has its own controller instance and its own
random generator, derived from the trial seed.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol, runtime_checkable

import numpy as np

from patchsort.config import Config
from patchsort.percept import Percept

Command = tuple[float, float]


@runtime_checkable
class Controller(Protocol):
    """What the simulation asks of a robot's controller."""

    #: whether ``act`` reads the percept (if no controller does, no camera is rendered).
    #: A controller may also define ``wants_percept() -> bool``: False when its next ``act``
    #: ignores the percept (it is then given None and its frame is not rendered). And
    #: ``needs_local_map = True`` to be given ``Percept.local_map`` (see ``wants_local_map``).
    needs_percept: bool

    @property
    def behaviour(self) -> str:
        """Name of the behaviour in control after the last ``act`` (for outputs and views)."""
        ...

    def act(self, percept: Percept | None) -> Command:
        """The drive command for this control step."""
        ...


def wants_percept(controller: Controller) -> bool:
    """Whether ``controller``'s next ``act`` reads a percept (its optional
    ``wants_percept()``, else ``needs_percept``)."""
    ask = getattr(controller, "wants_percept", None)
    return bool(controller.needs_percept and (ask is None or ask()))


def wants_local_map(controller: Controller) -> bool:
    """Whether ``controller`` reads ``Percept.local_map``: its optional ``needs_local_map``,
    or that of one of its ``layers`` (a subsumption controller). Vision builds local maps
    only when some controller does, so the paper's runs are unchanged and no slower."""
    layers = getattr(controller, "layers", ())
    return any(bool(getattr(x, "needs_local_map", False)) for x in (controller, *layers))


ControllerFactory = Callable[[Config, np.random.Generator], Controller]
_REGISTRY: dict[str, ControllerFactory] = {}


def register_controller(name: str, factory: ControllerFactory, *, replace: bool = False) -> None:
    """Make a controller selectable by name (``controller.name`` or ``--controller``).

    Args:
        name: the name users select it by.
        factory: called once per robot as ``factory(config, rng)``.
        replace: allow replacing an existing registration.
    """
    if name in _REGISTRY and not replace:
        raise ValueError(f"a controller named {name!r} is already registered")
    _REGISTRY[name] = factory


def controller_names() -> list[str]:
    _load_builtins()
    return sorted(_REGISTRY)


def make_controller(config: Config, rng: np.random.Generator) -> Controller:
    """A new controller of the configured kind for one robot."""
    _load_builtins()
    name = config.controller.name
    if name not in _REGISTRY:
        from patchsort.config import ConfigError

        raise ConfigError(f"controller.name: {name!r} is not a registered controller "
                          f"(choose from {', '.join(sorted(_REGISTRY))})")
    return _REGISTRY[name](config, rng)


def _load_builtins() -> None:
    """Import the modules that register the built-in controllers (once)."""
    import patchsort.control.wander  # noqa: F401

    try:
        import patchsort.control.controllers  # noqa: F401
    except ModuleNotFoundError as err:  # the paper's controllers are optional until built
        if err.name != "patchsort.control.controllers":
            raise
    import patchsort.control.bhd  # noqa: F401
    import patchsort.control.cachecons  # noqa: F401
    import patchsort.control.probseek  # noqa: F401
