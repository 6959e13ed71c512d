"""Damage attribution: the pure classification, the cluster rule it shares with the metric,
episode tags from controllers, and a scripted scenario through ``DamageTracker`` (no
physics: states are written by hand)."""

from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from patchsort.config import Config
from patchsort.control.base import Command, Controller, Counters
from patchsort.control.behaviours import ColourBackUp, Escape
from patchsort.control.bhd import BHDController
from patchsort.control.controllers import SEEKER
from patchsort.experiments.damage import (
    DamageTracker,
    EpisodeTagger,
    puck_cluster_sizes,
    pucks_taken,
    tally,
)
from patchsort.metrics import cluster_sizes
from patchsort.percept import Percept
from patchsort.world.bodies import RobotGeometry
from patchsort.world.physics import held_pucks
from patchsort.world.state import WorldState


# ---- the pure rule ---------------------------------------------------------------------
@pytest.mark.parametrize(("held_start", "held_end", "expected"), [
    ((), (0,), (0,)),        # picked a clustered puck: damage
    ((0,), (0,), ()),        # it was already carrying it: not this episode's doing
    ((), (2,), ()),          # a lone puck (cluster of 1): not damage
    ((), (), ()),            # holds nothing at the end
    ((2,), (1, 2), (1,)),    # carried a lone puck and picked a clustered one
])
def test_pucks_taken(held_start: tuple[int, ...], held_end: tuple[int, ...],
                     expected: tuple[int, ...]) -> None:
    sizes = np.array([2, 2, 1])
    assert pucks_taken(set(held_start), set(held_end), sizes) == expected


def test_min_size_is_a_parameter() -> None:
    assert pucks_taken(set(), {0}, [2], min_size=3) == ()
    assert pucks_taken(set(), {0}, [3], min_size=3) == (0,)


@pytest.mark.parametrize("rule", ["grid", "distance"])
def test_cluster_sizes_per_puck_follow_the_metric(rule: str) -> None:
    config = Config.paper().with_overrides({"metrics.rule": rule})
    rng = np.random.default_rng(4)
    for _ in range(20):
        xy = rng.uniform([-60, -40], [60, 40], size=(30, 2))
        col = rng.integers(0, 3, size=30)
        per_puck = puck_cluster_sizes(xy, col, config)
        for k, sizes in enumerate(cluster_sizes(xy, col, 3, config)):
            mine = per_puck[col == k]
            # each cluster of size s contributes s pucks labelled s
            assert sorted(mine.tolist()) == sorted(int(s) for s in sizes for _ in range(s))


# ---- episode tags ------------------------------------------------------------------------
class FakeController(Controller):
    """A controller whose observer contract (``behaviour``, ``counters``) the test sets step
    by step: all the tagger may read."""

    def __init__(self) -> None:
        self._behaviour = "none"
        self._counters = Counters()

    @property
    def behaviour(self) -> str:
        return self._behaviour

    @property
    def counters(self) -> Counters:
        return self._counters

    def act(self, percept: Percept | None) -> Command:
        raise AssertionError("the tagger never drives a controller")

    def set(self, behaviour: str, **counters: int) -> None:
        self._behaviour = behaviour
        self._counters = replace(self._counters, **counters)


def test_tags_split_cycles_and_keep_a_cycle_whole() -> None:
    c = FakeController()
    tagger = EpisodeTagger(c)
    script: list[tuple[str, dict[str, int]]] = [
        ("straight", {}), ("colour_back_up", {"deposits": 1}), ("colour_back_up", {}),
        ("colour_back_up", {"turns": 1}),  # a turning cycle right after the deposit cycle
        ("colour_back_up", {}), ("escape", {"escapes": 1}), ("escape", {}),
        ("escape", {"escapes": 2}), ("steer_away", {}), ("steer_away", {})]
    tags = []
    for behaviour, counters in script:
        c.set(behaviour, **counters)
        tags.append(tagger.tag(c))
    kinds = [t[0] for t in tags]
    assert kinds == ["straight", "deposit", "deposit", "turning", "turning", "escape",
                     "escape", "escape", "steer_away", "steer_away"]
    changes = sum(a != b for a, b in zip(tags, tags[1:], strict=False))
    assert changes == 5  # straight | deposit | turning | escape 1 | escape 2 | steer_away


def test_controllers_without_counters_use_their_behaviour_name() -> None:
    c = FakeController()
    c.set("turn")
    assert EpisodeTagger(c).tag(c) == ("turn", 0)


def test_baselines_report_their_state_and_their_counts_split_no_episode() -> None:
    """A state machine's state is its behaviour; its deposit counter belongs to no timed
    behaviour, so a push starts an episode by its name alone."""
    c = FakeController()
    tagger = EpisodeTagger(c)
    tags = []
    for state, deposits in [("forward", 0), ("push", 1), ("backup", 1), ("backup", 1),
                            ("turn", 1), ("forward", 1), ("push", 2)]:
        c.set(state, deposits=deposits)
        tags.append(tagger.tag(c))
    assert tags == [("forward", 0), ("push", 0), ("backup", 0), ("backup", 0), ("turn", 0),
                    ("forward", 0), ("push", 0)]


def test_real_controllers_expose_the_contract() -> None:
    """The paper's controllers sum their layers' counters; the baselines name their state."""
    from patchsort.control.controllers import build_subsumption

    config = Config.paper().with_overrides({"controller.colour_back_up.tau_match": 0.1,
                                            "controller.clusters.area_of_one": 40.0})
    seeker = build_subsumption(SEEKER, config, np.random.default_rng(0))
    assert seeker.behaviour == "none" and seeker.counters == Counters()
    escape, cbu = seeker.layer("escape"), seeker.layer("colour_back_up")
    assert isinstance(escape, Escape) and isinstance(cbu, ColourBackUp)
    escape.triggers, cbu.deposits, cbu.turns = 2, 3, 4
    assert seeker.counters == Counters(escapes=2, deposits=3, turns=4)
    bhd = BHDController(config, np.random.default_rng(0))
    assert bhd.behaviour == "forward" and bhd.counters == Counters()


# ---- a scripted scenario -----------------------------------------------------------------
class ScriptedSim:
    """Just what ``DamageTracker`` reads of a ``Simulation``: states and behaviours set by
    the script, one (state, behaviour) pair per step."""

    def __init__(self, config: Config, states: list[WorldState],
                 behaviours: list[str]) -> None:
        self.config = config
        self.world = SimpleNamespace(geometry=RobotGeometry.from_config(config))
        self.controllers: list[FakeController] = [FakeController()]
        self._states, self._behaviours = states, behaviours
        self.t = 0
        self.observers: list[Any] = []

    def state(self) -> WorldState:
        return self._states[self.t]

    def step(self) -> None:
        self.controllers[0].set(self._behaviours[self.t])
        self.t += 1
        for obs in self.observers:
            obs(self)


def held_offset(config: Config) -> float:
    """Robot-frame x (ahead of the centre) at which a puck's centre is held: the middle of
    the range ``held_pucks`` accepts, whatever the gripper's shape."""
    geom = RobotGeometry.from_config(config)
    xs = np.arange(0.0, 30.0, 0.05)
    st = WorldState(0, np.column_stack([xs, np.zeros_like(xs)]), np.zeros(len(xs), int),
                    np.zeros((1, 2)), np.zeros(1), ("red",))
    held = held_pucks(st, geom)[0]
    assert held, "no puck position on the centre line is held"
    return float(xs[held].mean())


def test_tracker_attributes_a_pick_up_to_the_episode_that_made_it() -> None:
    config = Config.paper()
    in_scoop = held_offset(config)  # robot-frame x of a held puck's centre
    red_pair = [[20.0, 0.0], [26.35, 0.0]]  # a red cluster of two
    lone_green = [[-40.0, 0.0]]

    def state(step: int, robot_x: float, pucks: list[list[float]]) -> WorldState:
        return WorldState(step, np.array(pucks), np.array([0, 0, 1]),
                          np.array([[robot_x, 0.0]]), np.array([0.0]), ("red", "green"))

    away = red_pair + lone_green
    holding = [[20.0, 0.0], [26.35, 0.0], [-40.0, 0.0]]
    states = [state(0, 0.0, away), state(1, 20.0 - in_scoop, holding),   # drove onto p0
              state(2, 0.0, [[0.0 + in_scoop, 0.0], [26.35, 0.0], [-40.0, 0.0]]),
              state(3, -40.0 - in_scoop, [[0.0 + in_scoop, 0.0], [26.35, 0.0],
                                          [-40.0, 0.0]])]  # p0 left behind, p2 scooped
    sim = ScriptedSim(config, states, ["straight", "steer_away", "colour_seek"])
    tracker = DamageTracker(sim)
    sim.observers.append(tracker.observe)
    for _ in range(3):
        sim.step()
    episodes = tracker.finish()
    assert [(e.kind, e.start, e.end, e.taken) for e in episodes] == [
        ("straight", 0, 1, (0,)),      # picked p0 out of the red pair
        ("steer_away", 1, 2, ()),      # still holds p0, held at its start: not counted
        ("colour_seek", 2, 3, ()),     # picked the lone green puck: not damage
    ]
    counts = tally(episodes)
    assert counts["straight"].took == 1 and counts["straight"].share == 1.0
    assert counts["escape"].episodes == 0 and counts["colour_seek"].took == 0
