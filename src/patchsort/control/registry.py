"""The registry of controllers: the names users select (``controller.name``,
``--controller``), what builds each one and the parameters a plugin declares.

The registry is lazy. A built-in controller is one line of ``BUILTINS``: its name and the
``"module:attr"`` of what builds it, imported only when the name is looked up. What it
names is a ``Controller`` subclass (built per robot as ``cls(config, rng)``), a factory
function of the same signature, or a non-empty sequence of ``Behaviour`` classes, highest
priority first, which becomes a subsumption controller. Installed packages add controllers
the same way through entry points in the group ``patchsort.controllers``, found on the
first lookup: a plugin that takes a built-in's name replaces it with a warning, and a
plugin that does not load fails only its own lookup, with a ``ConfigError`` naming it.

A name can also be a prefix and a path (``PREFIXED``): ``"sb3:ppo/model.zip"`` is the
PPO policy saved there (``patchsort.env.sb3policy``), loaded on its first lookup. Such names
are not listed by ``controller_names`` (they are files, not registrations).

What a controller is built with: the config, the robot's generator and, for a class or
factory that declares a ``facts`` parameter, the ``SensorFacts`` the simulation derives from
the camera (``base.build_with_facts``); one of the two-argument form is built as before.

A plugin's parameters: a plugin may declare a ``ControllerParams`` model (``config.py``),
registered with it (``params=`` of ``register_controller`` and ``register_behaviours``, or a
``Params`` attribute of the class or factory an entry point names). The config then takes
its section ``[controller.<name>]``, validates it by that model as the built-in sections
are validated, fills it with the defaults when the plugin is selected without one, and
dumps it with the rest (so a stored config repeats the trial and names its parameters);
any other unknown section is refused. The registry tells the config which model a name has
(``controller_params``, installed with ``config.set_plugin_params_lookup``). Built-in
controllers keep their typed sections (``controller.bhd``, ...), so a plugin with
parameters cannot take the name of one of those sections.

The registry sits above the interface: ``base.py`` (``Controller``) and ``controllers.py``
(the paper's behaviour lists) never import it, so naming a controller here creates no
import circle.

A new controller is an ordered list of behaviour classes registered by name. A behaviour
subclasses ``Behaviour`` (``arbiter.py``), is built per robot as ``cls(config, rng)`` and
has a ``name``, ``ready(percept)`` and ``act(percept) -> (forward, turn)``; the base's
defaults say it is never ``busy`` (mid-cycle: keeps control) nor ``blind`` (ignores the
percept while busy) and has no ``target``. Its parameters, if any, are a model registered
with the controller, read from the config::

    from pydantic import Field

    from patchsort import Config, Simulation
    from patchsort.config import ControllerParams
    from patchsort.control.arbiter import Behaviour
    from patchsort.control.behaviours import ColourBackUp, Escape, SteerAway
    from patchsort.control.registry import register_behaviours


    class TimidParams(ControllerParams):
        \"\"\"The timid controller's parameters: ``[controller.timid]`` in a config.\"\"\"

        shyness: float = Field(0.3, gt=0, le=1, description="robot fraction of the image "
                               "that makes it spin")


    class Spin(Behaviour):
        \"\"\"Turn on the spot while another robot fills a part of the image.\"\"\"

        name = "spin"

        def __init__(self, config, rng):
            self.shyness = config.controller.plugin_params(TimidParams).shyness

        def ready(self, percept):
            return percept.robot_fraction > self.shyness

        def act(self, percept):
            return (0.0, 1.0)


    register_behaviours("timid", [Escape, Spin, ColourBackUp, SteerAway], params=TimidParams)
    config = Config.paper().with_overrides({"controller.name": "timid",
                                            "controller.timid.shyness": 0.25})
    sim = Simulation(config, seed=1)
    sim.step(100)
    print(sim.behaviours())
    print(config.controller.plugin_params(TimidParams))  # shyness=0.25: [controller.timid]

For ``patchsort run --controller timid`` the registration must happen when patchsort starts:
a package of your own declares an entry point in the group ``patchsort.controllers`` whose
name is the controller's and whose value is the list of behaviour classes, a ``Controller``
subclass or a factory function, e.g. in its ``pyproject.toml``::

    [project.entry-points."patchsort.controllers"]
    timid = "my_robots:TIMID"   # TIMID = behaviour_factory([Escape, Spin, ...], params=...)

A list cannot carry parameters: to declare them, name a ``Controller`` subclass with a class
attribute ``Params = TimidParams``, or the factory ``behaviour_factory(layers,
params=TimidParams)`` returns. It is imported the first time its name is looked up (by a
config that selects it or holds its section, or by building its controller); a plugin that
fails to import, or names something else, fails only that lookup (a ``ConfigError`` naming
it).
"""

from __future__ import annotations

import importlib
import importlib.metadata
import inspect
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import lru_cache, partial

import numpy as np

from patchsort.config import (
    PLUGIN_SECTION,
    Config,
    ConfigError,
    ControllerConfig,
    ControllerParams,
    set_plugin_params_lookup,
)
from patchsort.control.arbiter import Behaviour
from patchsort.control.base import Controller, ControllerFactory, build_with_facts
from patchsort.control.behaviours import Straight
from patchsort.control.controllers import BehaviourClass, behaviour_factory
from patchsort.percept import NO_FACTS, SensorFacts

#: the entry point group installed packages declare their controllers in
ENTRY_POINT_GROUP = "patchsort.controllers"

#: the evolved controller whose genome is the config's [controller.evolved] section
#: (``patchsort evolve``'s trials); not in ``controller_names``, since it does nothing
#: without a genome (a comparison of "every controller" must not pick it)
EVOLVED = "evolved"

#: built-in controllers: name -> "module:attr" of a Controller class or a behaviour list
BUILTINS: dict[str, str] = {
    "proximal": "patchsort.control.controllers:PROXIMAL",
    "seeker": "patchsort.control.controllers:SEEKER",
    "wander": "patchsort.control.wander:Wander",
    "bhd": "patchsort.control.bhd:BHDController",
    "probseek": "patchsort.control.probseek:ProbSeekController",
    "cachecons": "patchsort.control.cachecons:CacheConsController",
}

#: controllers named by a prefix and a path: ``"sb3:ppo/model.zip"``. Each prefix maps to
#: the ``"module:attr"`` of a function ``factory_for(path) -> ControllerFactory``, imported
#: when such a name is first looked up, and called at every lookup: it keeps what it read
#: (a genome while its file is unchanged, a policy for the process)
PREFIXED: dict[str, str] = {
    "evolved:": "patchsort.control.evolved:genome_factory",
    "sb3:": "patchsort.env.sb3policy:sb3_factory",
}


@dataclass
class _Pending:
    """A registered name whose target is not imported yet: a built-in or a plugin."""

    source: str  # "module:attr", as BUILTINS or the entry point gives it
    plugin: bool
    load: Callable[[], object]


@dataclass(frozen=True)
class _Loaded:
    """A registered name whose target is imported: what builds it, and the model of its
    parameters (``[controller.<name>]``) if it declares one."""

    factory: ControllerFactory
    params: type[ControllerParams] | None = None


def _import(source: str) -> object:
    """The object ``"module:attr"`` names."""
    module, _, attr = source.partition(":")
    return getattr(importlib.import_module(module), attr)


_REGISTRY: dict[str, _Loaded | _Pending] | None = None


def _registry() -> dict[str, _Loaded | _Pending]:
    """The registry, filled with the built-ins and the plugins' names on first use."""
    global _REGISTRY
    if _REGISTRY is None:
        reg: dict[str, _Loaded | _Pending] = {
            name: _Pending(source, False, partial(_import, source))
            for name, source in BUILTINS.items()}
        for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
            if ep.name in BUILTINS:
                warnings.warn(f"controller plugin {ep.name!r} ({ep.value}) replaces the "
                              f"built-in controller of that name", stacklevel=3)
            reg[ep.name] = _Pending(ep.value, True, ep.load)
        _REGISTRY = reg
    return _REGISTRY


def register_controller(name: str, factory: ControllerFactory, *,
                        params: type[ControllerParams] | None = None,
                        replace: bool = False) -> None:
    """Make a controller selectable by name (``controller.name`` or ``--controller``).

    Args:
        name: the name users select it by.
        factory: called once per robot as ``factory(config, rng)``, or as
            ``factory(config, rng, facts=...)`` when it declares a ``facts`` parameter
            (the camera's ``SensorFacts``).
        params: the model of its parameters, the config's ``[controller.<name>]`` (a
            ``ControllerParams`` subclass); default: the factory's ``Params`` attribute, if
            any. Configs validated before this call do not know the section.
        replace: allow replacing an existing registration.

    Raises:
        ValueError: the name is taken (without ``replace``), or ``params`` cannot be a
            section of that name.
        TypeError: ``params`` is not a ``ControllerParams`` subclass.
    """
    reg = _registry()
    if name in reg and not replace:
        raise ValueError(f"a controller named {name!r} is already registered")
    model = params if params is not None else getattr(factory, "Params", None)
    problem = _params_problem(name, model)
    if problem is not None:
        raise (TypeError if problem.startswith("Params") else ValueError)(
            f"controller {name!r}: {problem}")
    reg[name] = _Loaded(factory, model)


def register_behaviours(name: str, layers: Sequence[BehaviourClass], *,
                        default: BehaviourClass = Straight,
                        params: type[ControllerParams] | None = None,
                        replace: bool = False) -> None:
    """Register a controller made of ``layers`` (highest priority first) as ``name``, with
    the model of its parameters ``params`` if it has any (see ``register_controller``).

    It is then selectable as ``controller.name = name`` in a config, or ``--controller
    name`` on the command line once the module that registers it is imported.
    """
    register_controller(name, behaviour_factory(layers, default), params=params,
                        replace=replace)


def controller_names() -> list[str]:
    """Every registered name, built-ins and plugins (loaded or not, broken or not)."""
    return sorted(_registry())


def controller_factory(name: str) -> ControllerFactory:
    """What builds the controller ``name`` (importing it on its first lookup).

    Raises:
        ConfigError: no controller has that name, or its module does not load or does not
            hold a controller (the message names the plugin or module).
    """
    return _loaded(name).factory


def controller_params(name: str) -> type[ControllerParams] | None:
    """The model of the parameters of the controller ``name``: None for a built-in (their
    sections are typed fields of the config), a name not registered, or a controller
    without parameters. A plugin not imported yet is imported (the config asks this of
    every plugin section it holds and of the selected controller).

    Raises:
        ConfigError: the plugin fails to load or declares unusable parameters.
    """
    if name == EVOLVED:
        return _evolved().params
    entry = _registry().get(name)
    if entry is None or isinstance(entry, _Pending) and not entry.plugin:
        return None
    return _loaded(name).params


def _prefixed(name: str) -> _Loaded | None:
    """The factory of a name with a ``PREFIXED`` prefix, or None. Kept apart from the
    registry: ``controller_names`` lists registered names, not files."""
    source = next((s for p, s in PREFIXED.items() if name.startswith(p)), None)
    if source is None:
        return None
    factory_for = _import(source)
    return _Loaded(factory_for(name.partition(":")[2]))  # type: ignore[operator]


def _loaded(name: str) -> _Loaded:
    """The registration of ``name``, importing a pending one; a ``PREFIXED`` name (a genome
    or policy file) is made by its prefix's factory."""
    if name == EVOLVED:
        return _evolved()
    reg = _registry()
    prefixed = None if name in reg else _prefixed(name)
    if prefixed is not None:
        return prefixed
    if name not in reg:
        raise ConfigError(f"controller.name: {name!r} is not a registered controller "
                          f"(choose from {', '.join(sorted(reg))}, or evolved:PATH for "
                          "a genome file)")
    entry = reg[name]
    if isinstance(entry, _Pending):
        entry = reg[name] = _factory_of(name, entry)
    return entry


def names_a_file(name: str) -> bool:
    """Whether ``name`` is a controller named by a file (a prefix of ``PREFIXED``:
    ``evolved:PATH``, ``sb3:PATH``) rather than a registered name."""
    return name.startswith(tuple(PREFIXED))


def check_controller(name: str, flag: str = "controller.name") -> None:
    """Refuse a name that builds no controller: not registered, a plugin that does not
    load, or ``evolved:PATH`` with a missing or malformed genome file (one line naming
    ``flag``)."""
    try:
        controller_factory(name)
    except ConfigError as err:
        raise ConfigError(flag + str(err).removeprefix("controller.name")) from None


@lru_cache(maxsize=1)
def _evolved() -> _Loaded:
    """The registration of ``evolved`` (imported on its first lookup, as a built-in)."""
    from patchsort.control.evolved import EvolvedParams, NeuralController

    return _Loaded(NeuralController, EvolvedParams)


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


def _factory_of(name: str, entry: _Pending) -> _Loaded:
    """Import a pending registration and turn what it names into a factory (and, for a
    plugin, the model of its parameters: the target's ``Params`` attribute)."""
    what = f"plugin {entry.source!r} (entry point {name!r} in {ENTRY_POINT_GROUP})" \
        if entry.plugin else f"built-in {entry.source!r}"
    try:
        target = entry.load()
    except Exception as err:  # any import-time failure of that module is its own fault
        raise ConfigError(f"controller.name: {name!r}: {what} failed to load: "
                          f"{type(err).__name__}: {err}") from err
    params = getattr(target, "Params", None) if entry.plugin else None
    problem = _params_problem(name, params)
    if problem is not None:
        raise ConfigError(f"controller.name: {name!r}: {what}: {problem}")
    if isinstance(target, type) and issubclass(target, Controller) or inspect.isfunction(target):
        return _Loaded(target, params)  # type: ignore[arg-type]  # checked when built
    if (isinstance(target, Sequence) and not isinstance(target, str) and target
            and all(isinstance(c, type) and issubclass(c, Behaviour) for c in target)):
        return _Loaded(behaviour_factory(target), params)
    raise ConfigError(f"controller.name: {name!r}: {what} is a {type(target).__name__}; "
                      "expected a Controller subclass, a factory function or a list of "
                      "Behaviour classes")


def _params_problem(name: str, params: object) -> str | None:
    """Why ``params`` cannot be the parameter model of a controller named ``name``; None
    when it can (or is None: no parameters)."""
    if params is None:
        return None
    if not (isinstance(params, type) and issubclass(params, ControllerParams)):
        return (f"Params is {params!r}, not a subclass of "
                "patchsort.config.ControllerParams")
    if name in ControllerConfig.model_fields:
        return (f"declares parameters, but [controller.{name}] is a built-in section "
                "of the config; choose another name")
    if not PLUGIN_SECTION.fullmatch(name):
        return ("declares parameters, so its name must be a plain TOML key (letters, "
                "digits, _ and -) to name its section [controller.<name>]")
    required = [f for f, info in params.model_fields.items() if info.is_required()]
    if required:
        return (f"its parameter {required[0]!r} has no default (a plugin selected without "
                "a section runs with its defaults)")
    return None


set_plugin_params_lookup(controller_params)
