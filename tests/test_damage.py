"""Damage attribution: the pure classification, the cluster rule it shares with the metric,
episode tags from controllers, and a scripted scenario through ``DamageTracker`` (no
physics: states are written by hand)."""

from __future__ import annotations

from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from patchsort.config import Config
from patchsort.experiments.damage import (
    DamageTracker,
    EpisodeTagger,
    puck_cluster_sizes,
    pucks_taken,
    tally,
)
from patchsort.metrics import cluster_sizes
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
@dataclass
class FakeLayer:
    name: str
    triggers: int = 0
    deposits: int = 0
    turns: int = 0


@dataclass
class FakeController:
    """A subsumption-like controller whose state the test sets step by step."""

    behaviour: str = "none"
    layers: dict[str, FakeLayer] = field(default_factory=lambda: {
        n: FakeLayer(n) for n in ("escape", "colour_back_up")})

    def layer(self, name: str) -> FakeLayer:
        return self.layers[name]

    def set(self, behaviour: str, **counters: int) -> None:
        self.behaviour = behaviour
        for key, value in counters.items():
            layer = self.layers["escape" if key == "triggers" else "colour_back_up"]
            setattr(layer, key, value)


def test_tags_split_cycles_and_keep_a_cycle_whole() -> None:
    c = FakeController()
    tagger = EpisodeTagger(c)
    script: list[tuple[str, dict[str, int]]] = [
        ("straight", {}), ("colour_back_up", {"deposits": 1}), ("colour_back_up", {}),
        ("colour_back_up", {"turns": 1}),  # a turning cycle right after the deposit cycle
        ("colour_back_up", {}), ("escape", {"triggers": 1}), ("escape", {}),
        ("escape", {"triggers": 2}), ("steer_away", {}), ("steer_away", {})]
    tags = []
    for behaviour, counters in script:
        c.set(behaviour, **counters)
        tags.append(tagger.tag(c))
    kinds = [t[0] for t in tags]
    assert kinds == ["straight", "deposit", "deposit", "turning", "turning", "escape",
                     "escape", "escape", "steer_away", "steer_away"]
    changes = sum(a != b for a, b in zip(tags, tags[1:], strict=False))
    assert changes == 5  # straight | deposit | turning | escape 1 | escape 2 | steer_away


def test_controllers_without_layers_use_their_behaviour_name() -> None:
    c = SimpleNamespace(behaviour="turn")
    assert EpisodeTagger(c).tag(c) == ("turn", 0)


# ---- a scripted scenario -----------------------------------------------------------------
class ScriptedSim:
    """Just what ``DamageTracker`` reads of a ``Simulation``: states and behaviours set by
    the script, one (state, behaviour) pair per step."""

    def __init__(self, config: Config, states: list[WorldState],
                 behaviours: list[str]) -> None:
        self.config = config
        self.world = SimpleNamespace(geometry=RobotGeometry.from_config(config))
        self.controllers: list[Any] = [FakeController()]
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
