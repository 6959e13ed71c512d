"""User controllers: an ordered list of behaviour classes registered by name."""

from __future__ import annotations

import numpy as np
from control_helpers import blob, config, percept

from patchsort.control.arbiter import Subsumption
from patchsort.control.base import controller_names, make_controller
from patchsort.control.behaviours import ColourBackUp, Escape, SteerAway
from patchsort.control.controllers import PROXIMAL, SEEKER, register_behaviours


class Spin:
    """The module docstring's example behaviour."""

    name = "spin"
    busy = False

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

    import patchsort.control.controllers as module

    example = module.__doc__.split("::", 1)[1].split("\nFor ``patchsort run", 1)[0]
    code = textwrap.dedent(example)
    code = code.replace('"timid"', '"timid-doc"')  # a name of its own in this process
    namespace: dict[str, object] = {}
    exec(compile(code, "controllers-docstring", "exec"), namespace)
    sim = namespace["sim"]
    assert sim.steps_done == 100 and sim.config.controller.name == "timid-doc"


def test_controllers_from_entry_points(monkeypatch) -> None:
    """An installed package can add a controller for the CLI without touching patchsort."""
    import patchsort.control.controllers as module

    class FakeEntryPoint:
        name = "timid-plugin"

        def load(self):
            return [Escape, Spin, SteerAway]

    monkeypatch.setattr(module, "entry_points", lambda group: [FakeEntryPoint()])
    assert module.load_entry_points() == ["timid-plugin"]
    cfg = config(**{"controller.name": "timid-plugin", "controller.escape.k": 0.0})
    ctl = make_controller(cfg, np.random.default_rng(3))
    assert [b.name for b in ctl.layers] == ["escape", "spin", "steer_away"]
