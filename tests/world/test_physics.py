"""The world on pymunk: drive calibration, placement rules, layouts and the scoop."""

from __future__ import annotations

import math

import numpy as np
import pymunk.batch as pbatch
import pytest

from patchsort.simulation import Simulation
from patchsort.world.arena import wall_distance
from patchsort.world.physics import PhysicsWorld, held_pucks
from tests.conftest import wander_config


def _lone_robot(heading_deg: float = 0.0) -> PhysicsWorld:
    cfg = wander_config(**{"robots.count": 1, "layout.pucks": [],
                           "layout.robots": [[-30.0, 0.0, heading_deg]]})
    sim = Simulation(cfg, seed=0)
    return sim.world


def _settle(world: PhysicsWorld, command: tuple[float, float], steps: int) -> np.ndarray:
    world.set_drive(np.array([command]))
    for _ in range(steps):
        world.step()
    return world.robot_velocities()[0]


def test_full_forward_settles_at_20_cm_per_s() -> None:
    world = _lone_robot()
    x0 = world.robots[0].position.x
    v = _settle(world, (1.0, 0.0), 30)
    assert abs(v[0] - 20.0) < 0.2
    # and it travels at that speed: one more second covers ~20 cm
    x1 = world.robots[0].position.x
    _settle(world, (1.0, 0.0), 14)
    assert abs(world.robots[0].position.x - x1 - 20.0) < 0.5
    assert x1 > x0


def test_full_turn_settles_at_1_46_rad_per_s() -> None:
    world = _lone_robot()
    w = _settle(world, (0.0, 1.0), 30)
    assert abs(w[2] - 1.46) < 0.02
    # a half turn takes about 10 control steps of 3/14 s
    a0 = world.robots[0].angle
    _settle(world, (0.0, 1.0), 30)
    assert abs((world.robots[0].angle - a0) - math.pi) < 0.15


def test_random_placement_keeps_spacing_and_margins() -> None:
    cfg = wander_config()
    for seed in range(5):
        st = Simulation(cfg, seed=seed).state()
        d = cfg.pucks.diameter
        gaps = np.hypot(*(st.puck_xy[:, None] - st.puck_xy[None]).transpose(2, 0, 1))
        np.fill_diagonal(gaps, np.inf)
        assert gaps.min() >= d - 1e-9
        assert wall_distance(cfg.table, st.puck_xy[:, 0], st.puck_xy[:, 1]).min() >= d / 2
        rob = np.hypot(*(st.robot_xy[:, None] - st.robot_xy[None]).transpose(2, 0, 1))
        np.fill_diagonal(rob, np.inf)
        assert rob.min() >= 2 * cfg.robots.length
        assert st.n_pucks == 30 and st.n_robots == 3


def test_seeds_give_different_layouts_and_same_seed_the_same() -> None:
    cfg = wander_config()
    a, b, c = (Simulation(cfg, seed=s).state() for s in (1, 1, 2))
    assert np.array_equal(a.puck_xy, b.puck_xy) and np.array_equal(a.robot_xy, b.robot_xy)
    assert not np.allclose(a.puck_xy, c.puck_xy)


def test_explicit_layout_is_used() -> None:
    cfg = wander_config(**{"robots.count": 1, "layout.pucks": [[10.0, 5.0, "pink"]],
                           "layout.robots": [[-20.0, 3.0, 90.0]]})
    st = Simulation(cfg, seed=0).state()
    assert st.puck_xy.tolist() == [[10.0, 5.0]] and st.puck_colour.tolist() == [2]
    assert st.robot_xy.tolist() == [[-20.0, 3.0]]
    assert math.isclose(st.robot_heading[0], math.pi / 2)


def test_pushing_forward_keeps_a_puck_in_the_scoop_and_backing_up_leaves_it() -> None:
    geom_front = 6.25 + 3.2
    cfg = wander_config(**{"robots.count": 1, "layout.pucks": [[geom_front - 40.0, 0.0, "red"]],
                           "layout.robots": [[-40.0, 0.0, 0.0]]})
    sim = Simulation(cfg, seed=0)
    w = sim.world
    assert held_pucks(sim.state(), w.geometry) == [[0]]
    _settle(w, (1.0, 0.0), 42)
    _settle(w, (1.0, 0.6), 21)  # a curve: the arms carry the puck round with the robot
    st = w.snapshot(0)
    assert held_pucks(st, w.geometry) == [[0]]
    _settle(w, (-1.0, 0.0), 15)
    st = w.snapshot(0)
    assert held_pucks(st, w.geometry) == [[]]
    assert np.hypot(*(st.puck_xy[0] - st.robot_xy[0])) > geom_front + 2.0


def test_batch_snapshot_equals_body_by_body_reads() -> None:
    sim = Simulation(wander_config(**{"robots.count": 4}), seed=2)
    for _ in range(5):
        sim.step(40)
        fast, slow = sim.world.snapshot(1), sim.world.snapshot_slow(1)
        for name in ("puck_xy", "robot_xy", "robot_heading", "puck_colour"):
            assert np.array_equal(getattr(fast, name), getattr(slow, name)), name


def test_resting_pucks_sleep_and_wake_when_pushed() -> None:
    """Sleeping (Box2D's default, which the paper's JBox2D had on) freezes idle pucks only:
    a robot driving into a sleeping puck wakes it and pushes it as before."""
    cfg = wander_config(**{"robots.count": 1, "layout.pucks": [[0.0, 0.0, "red"]],
                           "layout.robots": [[-40.0, 0.0, 0.0]]})
    world = Simulation(cfg, seed=0).world
    for _ in range(30):  # 2 s with the robot at rest: the puck falls asleep
        world.step()
    assert world.pucks[0].is_sleeping
    world.set_drive(np.array([[1.0, 0.0]]))
    for _ in range(60):
        world.step()
    assert world.snapshot(0).puck_xy[0, 0] > 10.0, "the pushed puck must move"
    awake = Simulation(cfg.with_overrides({"physics.sleep_time": 0.0}), seed=0).world
    for _ in range(30):
        awake.step()
    assert not awake.pucks[0].is_sleeping


def test_batch_snapshot_follows_bodies_as_they_sleep_and_wake() -> None:
    """Chipmunk reorders its body list as bodies sleep and wake; rows are found by id."""
    sim = Simulation(wander_config(**{"robots.count": 3}), seed=5)
    seen_asleep = 0
    orders = set()
    for _ in range(20):
        sim.step(25)
        seen_asleep += sum(b.is_sleeping for b in sim.world.pucks)
        buf = pbatch.Buffer()
        pbatch.get_space_bodies(sim.world.space, pbatch.BodyFields.BODY_ID, buf)
        orders.add(bytes(buf.int_buf()))
        fast, slow = sim.world.snapshot(1), sim.world.snapshot_slow(1)
        for name in ("puck_xy", "robot_xy", "robot_heading", "puck_colour"):
            assert np.array_equal(getattr(fast, name), getattr(slow, name)), name
    assert seen_asleep > 0
    assert len(orders) > 1, "the batch order should change as bodies sleep and wake"


@pytest.mark.parametrize("field", ["physics.sleep_time", "physics.sleep_speed"])
def test_negative_sleep_settings_are_refused(field: str) -> None:
    from patchsort.config import ConfigError

    with pytest.raises(ConfigError, match=field.split(".")[1]):
        wander_config(**{field: -1.0})
