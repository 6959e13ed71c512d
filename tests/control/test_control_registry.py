"""The registry of controllers: built-ins named lazily, user controllers (an ordered list of
behaviour classes registered by name) and entry-point plugins found on the first lookup."""

from __future__ import annotations

import importlib.metadata
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from control_helpers import blob, config, percept

import patchsort.control.registry as registry
from patchsort.config import ConfigError
from patchsort.control.arbiter import Behaviour, Subsumption
from patchsort.control.behaviours import ColourBackUp, Escape, SteerAway
from patchsort.control.controllers import PROXIMAL, SEEKER
from patchsort.control.registry import controller_names, make_controller, register_behaviours
from patchsort.control.wander import Wander


class Spin(Behaviour):
    """The module docstring's example behaviour."""

    name = "spin"

    def __init__(self, config, rng):
        self.rng = rng

    def ready(self, percept):
        return percept.robot_fraction > 0.3

    def act(self, percept):
        return (0.0, 1.0)


def test_paper_controllers_are_registered_in_the_paper_order() -> None:
    assert {"proximal", "seeker", "wander"} <= set(controller_names())
    names = [cls.name for cls in PROXIMAL]
    assert names == ["escape", "colour_back_up", "steer_away"]
    assert [cls.name for cls in SEEKER] == [*names, "colour_seek"]
    ctl = make_controller(config(**{"controller.name": "seeker"}), np.random.default_rng(0))
    assert isinstance(ctl, Subsumption) and ctl.needs_percept
    assert [b.name for b in ctl.layers] == [*names, "colour_seek"]


def test_user_controller_from_a_list_of_behaviour_classes() -> None:
    register_behaviours("timid-test", [Escape, Spin, ColourBackUp, SteerAway], replace=True)
    cfg = config(**{"controller.name": "timid-test", "controller.escape.k": 0.0})
    ctl = make_controller(cfg, np.random.default_rng(1))
    assert ctl.act(percept(robot_fraction=0.5)) == (0.0, 1.0)
    assert ctl.behaviour == "spin"
    assert ctl.act(percept()) == (1.0, 0.0) and ctl.behaviour == "straight"


def test_target_is_exposed_while_colour_seek_drives() -> None:
    ctl = make_controller(config(**{"controller.name": "seeker"}), np.random.default_rng(2))
    b = blob(0, 7.0, bearing=0.3)
    ctl.act(percept(blobs=(b,)))
    assert ctl.behaviour == "colour_seek" and ctl.target is b
    ctl.act(percept(wall_left=4))
    assert ctl.behaviour == "steer_away" and ctl.target is None



def test_default_controller_is_seeker() -> None:
    from patchsort.config import Config

    assert Config.paper().controller.name == "seeker"


def test_module_docstring_example_runs() -> None:
    """The README copies this example: it must run as written."""
    import textwrap

    example = registry.__doc__.split("::", 1)[1].split("\nFor ``patchsort run", 1)[0]
    code = textwrap.dedent(example)
    code = code.replace('"timid"', '"timid-doc"')  # a name of its own in this process
    code = code.replace('"controller.timid.', '"controller.timid-doc.')
    namespace: dict[str, object] = {}
    exec(compile(code, "registry-docstring", "exec"), namespace)
    sim = namespace["sim"]
    assert sim.steps_done == 100 and sim.config.controller.name == "timid-doc"
    spin = sim.controllers[0].layer("spin")
    assert spin.shyness == 0.25, "the behaviour reads its controller's parameters"
    assert "[controller.timid-doc]\nshyness = 0.25\n" in sim.config.to_toml()


class FakeEntryPoint:
    """An installed package's entry point: ``load`` imports its value (counted)."""

    def __init__(self, name: str, value: str, target: object = None,
                 error: Exception | None = None) -> None:
        self.name, self.value = name, value
        self.target, self.error = target, error
        self.loads = 0

    def load(self) -> object:
        self.loads += 1
        if self.error is not None:
            raise self.error
        return self.target


@pytest.fixture
def plugins(monkeypatch: pytest.MonkeyPatch):
    """Install fake entry points and start from an empty registry (restored afterwards)."""

    def install(*eps: FakeEntryPoint) -> None:
        def entry_points(group: str) -> list[FakeEntryPoint]:
            return list(eps) if group == "patchsort.controllers" else []

        monkeypatch.setattr(importlib.metadata, "entry_points", entry_points)
        monkeypatch.setattr(registry, "_REGISTRY", None)

    return install


def test_a_plugin_is_listed_at_once_and_imported_on_its_first_lookup(plugins) -> None:
    """An installed package can add a controller for the CLI without touching patchsort."""
    ep = FakeEntryPoint("timid-plugin", "my_robots:TIMID", [Escape, Spin, SteerAway])
    plugins(ep)
    assert "timid-plugin" in controller_names() and ep.loads == 0
    cfg = config(**{"controller.name": "timid-plugin", "controller.escape.k": 0.0})
    ctl = make_controller(cfg, np.random.default_rng(3))
    assert isinstance(ctl, Subsumption)
    assert [b.name for b in ctl.layers] == ["escape", "spin", "steer_away"]
    make_controller(cfg, np.random.default_rng(4))
    assert ep.loads == 1, "a plugin is imported once"


def test_a_plugin_may_name_a_controller_class(plugins) -> None:
    plugins(FakeEntryPoint("drift", "my_robots:Drift", Wander))
    ctl = make_controller(config(**{"controller.name": "drift"}), np.random.default_rng(0))
    assert isinstance(ctl, Wander) and not ctl.wants_percept()


def test_a_plugin_that_replaces_a_built_in_warns(plugins) -> None:
    plugins(FakeEntryPoint("seeker", "my_robots:SEEKER", [Spin]))
    with pytest.warns(UserWarning, match="'seeker' .*replaces the built-in"):
        names = controller_names()
    assert names.count("seeker") == 1
    ctl = make_controller(config(**{"controller.name": "seeker"}), np.random.default_rng(0))
    assert isinstance(ctl, Subsumption) and [b.name for b in ctl.layers] == ["spin"]


@pytest.mark.parametrize("ep, says", [
    (FakeEntryPoint("broken", "no_such_pkg:X", error=ModuleNotFoundError("no_such_pkg")),
     "plugin 'no_such_pkg:X' .*failed to load: ModuleNotFoundError"),
    (FakeEntryPoint("broken", "my_robots:N", target=42), "plugin 'my_robots:N' .*is a int"),
    (FakeEntryPoint("broken", "my_robots:L", target=[Escape, object]),
     "plugin .* is a list; expected a Controller subclass"),
])
def test_a_broken_plugin_fails_only_its_own_lookup(plugins, ep: FakeEntryPoint,
                                                   says: str) -> None:
    plugins(ep, FakeEntryPoint("fine", "my_robots:FINE", [Spin]))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no built-in is replaced: no warning
        assert {"broken", "fine", "seeker", "wander"} <= set(controller_names())
    with pytest.raises(ConfigError, match=f"controller.name: 'broken': {says}"):
        make_controller(config(**{"controller.name": "broken"}), np.random.default_rng(0))
    for name in ("fine", "seeker", "wander"):
        make_controller(config(**{"controller.name": name}), np.random.default_rng(0))
    with pytest.raises(ConfigError, match="'broken'"):  # and it keeps failing, clearly
        make_controller(config(**{"controller.name": "broken"}), np.random.default_rng(0))


def test_built_ins_are_module_attr_names_imported_on_lookup(plugins, monkeypatch,
                                                            tmp_path: Path) -> None:
    """A built-in is one line of BUILTINS; its module is imported only when it is used."""
    (tmp_path / "lazy_ctl_mod.py").write_text(
        "from patchsort.control.wander import Wander\n\n\nclass Lazy(Wander):\n    pass\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setitem(registry.BUILTINS, "lazy", "lazy_ctl_mod:Lazy")
    monkeypatch.delitem(sys.modules, "lazy_ctl_mod", raising=False)
    plugins()
    assert "lazy" in controller_names()
    assert "lazy_ctl_mod" not in sys.modules
    ctl = make_controller(config(**{"controller.name": "lazy"}), np.random.default_rng(0))
    assert type(ctl).__name__ == "Lazy" and "lazy_ctl_mod" in sys.modules


def test_unknown_names_and_non_behaviours_are_refused(plugins) -> None:
    plugins()
    with pytest.raises(ConfigError, match="'nope' is not a registered controller"):
        make_controller(config(**{"controller.name": "nope"}), np.random.default_rng(0))
    with pytest.raises(TypeError, match="Behaviour subclasses"):
        register_behaviours("bad", [Escape, object])  # type: ignore[list-item]
    with pytest.raises(ValueError, match="already registered"):
        register_behaviours("seeker", SEEKER)


def test_facts_reach_what_takes_them_and_two_argument_factories_build_as_before(plugins
                                                                                ) -> None:
    """The camera's facts go to a controller class or factory that declares ``facts`` and,
    in a subsumption, to the behaviours that do (colour_back_up); a plugin of the older
    two-argument form ``(config, rng)`` is built exactly as before."""
    from patchsort.config import Config
    from patchsort.control.base import takes_facts
    from patchsort.percept import NO_FACTS, SensorFacts

    class Told(Wander):
        def __init__(self, config, rng, facts=NO_FACTS):
            super().__init__(config, rng)
            self.facts = facts

    def two_arguments(config, rng):
        return Wander(config, rng)

    def keywords(config, rng, **kwargs):
        assert not kwargs, "facts go only to a callable that names them"
        return Wander(config, rng)

    assert takes_facts(Told) and not takes_facts(Wander) and not takes_facts(two_arguments)
    assert not takes_facts(keywords) and takes_facts(ColourBackUp) and not takes_facts(Spin)
    plugins(FakeEntryPoint("told", "my_robots:Told", Told),
            FakeEntryPoint("old", "my_robots:old", two_arguments),
            FakeEntryPoint("kw", "my_robots:kw", keywords))
    facts = SensorFacts(tau_match=0.15, tau_no_match=0.3)
    ctl = make_controller(config(**{"controller.name": "told"}), np.random.default_rng(0), facts)
    assert isinstance(ctl, Told) and ctl.facts is facts
    for name in ("old", "kw"):
        ctl = make_controller(config(**{"controller.name": name}), np.random.default_rng(0),
                              facts)
        assert type(ctl) is Wander
    register_behaviours("told-layers", [Escape, Spin, ColourBackUp], replace=True)
    paper = Config.paper().with_overrides({"controller.name": "told-layers"})
    ctl = make_controller(paper, np.random.default_rng(0), facts)
    assert isinstance(ctl, Subsumption)
    cbu = ctl.layer("colour_back_up")
    assert (cbu.tau_match, cbu.tau_no_match) == (0.15, 0.3)
