"""The world on pymunk: drive calibration and damping law, placement rules, layouts, the
gripper pocket and its bow, sleeping (opt-in)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from patchsort.config import Config
from patchsort.control.behaviours import ColourBackUp
from patchsort.percept import Percept
from patchsort.simulation import Simulation
from patchsort.world.arena import wall_distance
from patchsort.world.bodies import RobotGeometry
from patchsort.world.physics import PhysicsWorld, held_pucks
from tests.conftest import wander_config

LAWS = ["jbox2d_2_1", "box2d"]
GEOM = RobotGeometry.from_config(Config.paper())
HELD = GEOM.gripper_centre - 0.4  # robot-frame x of a puck resting at the pocket's back

#: with ``engine_substeps`` > 1 and the damping all in the first Chipmunk step (745a38d),
#: the velocity at physics-step ends settles at the configured value but sags within the
#: step, so bodies travel slower: 16.4 cm/s and 1.20 rad/s at the defaults, 17.9 and 1.31
#: with the box2d law; with engine_substeps = 1 both are exact

def _lone_robot(heading_deg: float = 0.0, **overrides: object) -> PhysicsWorld:
    cfg = wander_config(**{"robots.count": 1, "layout.pucks": [],
                           "layout.robots": [[-30.0, 0.0, heading_deg]], **overrides})
    world = Simulation(cfg, seed=0).world
    assert isinstance(world, PhysicsWorld)
    return world


def _physics(sim: Simulation) -> PhysicsWorld:
    """The simulation's world as the pymunk implementation (for its test-facing readers)."""
    assert isinstance(sim.world, PhysicsWorld)
    return sim.world


def _settle(world: PhysicsWorld, command: tuple[float, float], steps: int) -> np.ndarray:
    world.set_drive(np.array([command]))
    for _ in range(steps):
        world.step()
    return world.robot_velocities()[0]


@pytest.mark.parametrize("law", LAWS)
def test_full_forward_settles_at_20_cm_per_s(law: str) -> None:
    world = _lone_robot(**{"physics.damping_law": law})
    assert world.config.robots.max_speed == 20.0
    v = _settle(world, (1.0, 0.0), 30)
    assert abs(v[0] - 20.0) < 0.2 and abs(v[1]) < 1e-6


@pytest.mark.parametrize("law", LAWS)
def test_full_forward_travels_at_20_cm_per_s(law: str) -> None:
    world = _lone_robot(**{"physics.damping_law": law})
    x0 = world.robot_poses()[0, 0]
    _settle(world, (1.0, 0.0), 30)
    # and it travels at that speed: one more second covers ~20 cm
    x1 = world.robot_poses()[0, 0]
    _settle(world, (1.0, 0.0), 14)
    assert abs(world.robot_poses()[0, 0] - x1 - 20.0) < 0.5
    assert x1 > x0


@pytest.mark.parametrize("law", LAWS)
def test_full_turn_settles_at_1_46_rad_per_s(law: str) -> None:
    world = _lone_robot(**{"physics.damping_law": law})
    assert world.config.robots.max_turn_rate == 1.46
    w = _settle(world, (0.0, 1.0), 30)
    assert abs(w[2] - 1.46) < 0.02


@pytest.mark.parametrize("law", LAWS)
def test_full_turn_half_turn_takes_about_10_control_steps(law: str) -> None:
    world = _lone_robot(**{"physics.damping_law": law})
    _settle(world, (0.0, 1.0), 30)
    # a half turn takes about 10 control steps of 3/14 s
    a0 = world.robot_poses()[0, 2]
    _settle(world, (0.0, 1.0), 30)
    assert abs((world.robot_poses()[0, 2] - a0) - math.pi) < 0.15


def coasting_by_hand(v0: float, dt: float, c: float, law: str, substeps: int) -> float:
    """Distance a body coasts from speed ``v0`` once its drive stops, by hand.

    JBox2D 2.1.2 (Island.solve) per physics step: v <- v * k with k = clamp(1 - dt c, 0, 1)
    (the later Box2D: k = 1 / (1 + dt c)), then x += v * dt: in all sum_n dt v0 k^n =
    dt v0 k / (1 - k). Chipmunk's semi-implicit Euler moves positions with the velocity
    of the step before (x += v h, then v is updated) over ``substeps`` steps of h = dt /
    substeps, the damping in the first: one Chipmunk step of lag, h v0, on top.
    """
    k = 1.0 / (1.0 + dt * c) if law == "box2d" else min(1.0, max(0.0, 1.0 - dt * c))
    jbox2d = 0.0
    v = v0
    for _ in range(2000):  # the series, term by term
        v *= k
        jbox2d += v * dt
    assert jbox2d == pytest.approx(dt * v0 * k / (1.0 - k), rel=1e-12)
    # the same walk, step by step as Chipmunk takes it
    h, x, v = dt / substeps, 0.0, v0
    for _ in range(2000):
        for sub in range(substeps):
            x += v * h
            if sub == 0:
                v *= k
    assert x == pytest.approx(jbox2d + h * v0, rel=1e-12)
    return x


@pytest.mark.parametrize("law", LAWS)
def test_coasting_distance_follows_the_damping_law(law: str) -> None:
    """After the drive stops at full speed the robot coasts the law's distance: 0.57 cm
    plus one Chipmunk step of lag at the defaults (JBox2D 2.1.2: k = 0.286 per 1/14 s),
    2.0 cm plus the lag with the later Box2D law (k = 0.583)."""
    world = _lone_robot(**{"physics.damping_law": law})
    ph = world.config.physics
    v0 = _settle(world, (1.0, 0.0), 40)[0]
    x0 = world.robot_poses()[0, 0]
    _settle(world, (0.0, 0.0), 200)
    coast = world.robot_poses()[0, 0] - x0
    expected = coasting_by_hand(v0, ph.dt, ph.linear_damping, law, ph.engine_substeps)
    assert coast == pytest.approx(expected, rel=1e-6)
    assert world.robot_velocities()[0] == pytest.approx(0.0, abs=1e-9)
    if law == "jbox2d_2_1":
        assert expected - ph.dt / ph.engine_substeps * v0 == pytest.approx(0.5714, abs=1e-3)
    else:
        assert expected - ph.dt / ph.engine_substeps * v0 == pytest.approx(2.0, abs=1e-3)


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
        # two robot lengths of the whole outline, hull and gripper (the code's SRV_LENGTH)
        assert rob.min() >= 2 * RobotGeometry.from_config(cfg).overall_length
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


def _robot_with_puck(puck_local: tuple[float, float], robot: tuple[float, float] = (-40.0, 0.0),
                     **overrides: object) -> Simulation:
    """One robot heading +x at ``robot`` with one red puck at ``puck_local`` in its frame."""
    x, y = robot
    cfg = wander_config(**{"robots.count": 1,
                           "layout.pucks": [[x + puck_local[0], y + puck_local[1], "red"]],
                           "layout.robots": [[x, y, 0.0]], **overrides})
    return Simulation(cfg, seed=0)


def _held_every_step(w: PhysicsWorld, command: tuple[float, float], steps: int) -> bool:
    w.set_drive(np.array([command]))
    ok = True
    for _ in range(steps):
        w.step()
        ok &= held_pucks(w.snapshot(0), w.geometry) == [[0]]
    return ok


def test_pushing_forward_keeps_a_puck_in_the_pocket_and_backing_up_leaves_it() -> None:
    sim = _robot_with_puck((HELD, 0.0))
    w = _physics(sim)
    assert held_pucks(sim.state(), w.geometry) == [[0]]
    assert _held_every_step(w, (1.0, 0.0), 42)
    assert _held_every_step(w, (1.0, 0.6), 21)  # a curve: the arc carries the puck round
    _settle(w, (-1.0, 0.0), 15)
    st = w.snapshot(0)
    assert held_pucks(st, w.geometry) == [[]]
    # left behind: the puck is now beyond the bow's front, and it no longer moves
    assert np.hypot(*(st.puck_xy[0] - st.robot_xy[0])) > GEOM.gripper_centre + GEOM.gripper_radius
    _settle(w, (-1.0, 0.0), 15)
    assert w.snapshot(0).puck_xy[0] == pytest.approx(st.puck_xy[0], abs=1e-3)


def test_backing_up_from_rest_leaves_the_puck_where_it_was() -> None:
    """A puck is only pushed, never attached: backing up does not drag it along."""
    sim = _robot_with_puck((HELD, 0.0))
    w = _physics(sim)
    before = sim.state().puck_xy[0].copy()
    _settle(w, (-1.0, 0.0), 14)
    st = w.snapshot(0)
    assert held_pucks(st, w.geometry) == [[]]
    assert np.abs(st.puck_xy[0] - before).max() < 0.05
    assert st.robot_xy[0, 0] < -40.0 - 10.0  # the robot did back off


def test_a_held_puck_stays_in_the_pocket_through_a_full_spin() -> None:
    """360 degrees on the spot at full turn (forward 0): the pocket's arc keeps the puck."""
    sim = _robot_with_puck((HELD, 0.0), robot=(0.0, 0.0))
    w = _physics(sim)
    a0 = w.robot_poses()[0, 2]
    w.set_drive(np.array([(0.0, 1.0)]))
    steps = 0
    while w.robot_poses()[0, 2] - a0 < 2 * math.pi:
        w.step()
        steps += 1
        assert held_pucks(w.snapshot(0), w.geometry) == [[0]], steps
        assert steps < 400
    assert _held_every_step(w, (0.0, -1.0), 30)  # and back the other way


@pytest.mark.parametrize("angle", [90.0, 135.0, 180.0, 225.0, 270.0])
def test_a_held_puck_stays_in_the_pocket_through_colour_back_up_turns(angle: float) -> None:
    """The turning cycle's planned commands (a pure spin of ``angle`` degrees, as
    ColourBackUp plans it, turn_forward from the config) drive the real world: the puck
    stays held at every physics step, to either side."""
    for side in (1, -1):
        cfg_over = {"controller.colour_back_up.turn_min_deg": angle,
                    "controller.colour_back_up.turn_max_deg": angle,
                    "controller.colour_back_up.tau_match": 0.2}
        sim = _robot_with_puck((HELD, 0.0), robot=(0.0, 0.0), **cfg_over)
        w, cfg = _physics(sim), sim.config
        cbu = ColourBackUp(cfg, np.random.default_rng(0))
        assert cbu.ready(Percept(bz=np.array([0.9, 0.0, 0.0]), carrying=None))
        assert cbu.cycle == "turning"
        # the wall on the other side picks the turn's side
        wall = Percept(bz=np.zeros(3), wall_left=5 if side < 0 else 0,
                       wall_right=5 if side > 0 else 0)
        a0 = w.robot_poses()[0, 2]
        commands = []
        while cbu.busy:
            cmd = cbu.act(wall)
            commands.append(cmd)
            assert _held_every_step(w, cmd, cfg.physics.substeps), (angle, side, len(commands))
        assert commands and all(c == (cfg.controller.colour_back_up.turn_forward,
                                      side * cfg.controller.colour_back_up.turn)
                                for c in commands)
        turned = side * (w.robot_poses()[0, 2] - a0)
        assert turned > math.radians(angle) / 2  # it did spin, the planned way


def test_a_puck_driven_into_the_mouth_passes_the_bow_into_the_pocket() -> None:
    """The bow disc stops walls and robots only: a puck ahead, on the axis or a little off
    it, is driven through the bow's disc into the pocket and stays there."""
    for y in (0.0, 1.0, -1.5):
        sim = _robot_with_puck((GEOM.gripper_centre + GEOM.gripper_radius + 8.0, y))
        w = _physics(sim)
        assert held_pucks(sim.state(), w.geometry) == [[]]
        _settle(w, (1.0, 0.0), 42)
        st = w.snapshot(0)
        assert held_pucks(st, w.geometry) == [[0]], y
        c, s = math.cos(st.robot_heading[0]), math.sin(st.robot_heading[0])
        d = st.puck_xy[0] - st.robot_xy[0]
        local = (d[0] * c + d[1] * s, -d[0] * s + d[1] * c)
        slack = GEOM.gripper_radius - sim.config.pucks.radius
        assert math.hypot(local[0] - GEOM.gripper_centre, local[1]) <= slack + 0.2, y


def _front_points(x: float, y: float, h: float) -> dict[str, tuple[float, float]]:
    """World points of the bow's front and the arc's two lips of a robot at (x, y, h)."""
    c, s = math.cos(h), math.sin(h)
    lx, ly = GEOM.lip()
    local = {"bow": (GEOM.gripper_centre + GEOM.gripper_radius, 0.0),
             "lip_l": (lx, ly), "lip_r": (lx, -ly)}
    return {k: (x + c * u - s * v, y + s * u + c * v) for k, (u, v) in local.items()}


def test_the_bow_stops_a_robot_at_a_wall_before_the_arc_touches() -> None:
    """Head-on into the rim's straight side: the bow's front comes to rest at the rim, the
    arc's lips (the gripper's foremost edges) stay clear of it by about R (1 - cos 65)."""
    cfg = wander_config(**{"robots.count": 1, "layout.pucks": [],
                           "layout.robots": [[0.0, 20.0, 90.0]]})
    w = _physics(Simulation(cfg, seed=0))
    _settle(w, (1.0, 0.0), 60)
    st = w.snapshot(0)
    assert abs(w.robot_velocities()[0][0]) < 0.05  # stopped
    pts = _front_points(*st.robot_xy[0], st.robot_heading[0])
    gap = {k: float(wall_distance(cfg.table, *p)) for k, p in pts.items()}
    assert abs(gap["bow"]) < 0.25, gap  # resting on the rim (Chipmunk's slop)
    clear = GEOM.gripper_radius * (1 - math.cos(math.radians(GEOM.gripper_mouth_deg)))
    assert gap["lip_l"] > clear - 0.3 and gap["lip_r"] > clear - 0.3, gap


def test_the_bows_stop_two_robots_head_on_before_their_arcs_touch() -> None:
    """Two robots driving into each other on one axis stop bow to bow: their centres rest
    about 2 (gripper_centre + R) apart, and the arcs' lips do not meet."""
    cfg = wander_config(**{"robots.count": 2, "layout.pucks": [],
                           "layout.robots": [[-20.0, 0.0, 0.0], [20.0, 0.0, 180.0]]})
    w = _physics(Simulation(cfg, seed=0))
    w.set_drive(np.array([(1.0, 0.0), (1.0, 0.0)]))
    for _ in range(60):
        w.step()
    st = w.snapshot(0)
    gap = float(np.hypot(*(st.robot_xy[0] - st.robot_xy[1])))
    tip = GEOM.gripper_centre + GEOM.gripper_radius
    assert gap == pytest.approx(2 * tip, abs=0.3)
    a = _front_points(*st.robot_xy[0], st.robot_heading[0])
    b = _front_points(*st.robot_xy[1], st.robot_heading[1])
    lips = min(math.dist(a[i], b[j]) for i in ("lip_l", "lip_r") for j in ("lip_l", "lip_r"))
    assert lips > 2 * GEOM.gripper_radius * (1 - math.cos(math.radians(65))) - 0.3


def test_batch_snapshot_equals_body_by_body_reads() -> None:
    sim = Simulation(wander_config(**{"robots.count": 4}), seed=2)
    for _ in range(5):
        sim.step(40)
        fast, slow = _physics(sim).snapshot(1), _physics(sim).snapshot_slow(1)
        for name in ("puck_xy", "robot_xy", "robot_heading", "puck_colour"):
            assert np.array_equal(getattr(fast, name), getattr(slow, name)), name


@pytest.mark.parametrize("overrides", [{}, {"physics.engine_substeps": 1},
                                       {"physics.angular_damping": 6.0}])
def test_direct_chipmunk_step_equals_the_step_through_pymunks_wrappers(
        overrides: dict[str, object]) -> None:
    """``step`` calls Chipmunk directly; ``step_wrapped`` makes the same calls through
    pymunk's Python API: two worlds of one trial, driven alike, stay equal bit for bit."""
    cfg = wander_config(**{"robots.count": 3, **overrides})
    fast, slow = _physics(Simulation(cfg, seed=4)), _physics(Simulation(cfg, seed=4))
    rng = np.random.default_rng(0)
    for k in range(120):
        commands = rng.uniform(-1.2, 1.2, (3, 2)) if k % 10 else np.zeros((3, 2))
        for world in (fast, slow):
            world.set_drive(commands)
        fast.step()
        slow.step_wrapped()
    a, b = fast.snapshot(0), slow.snapshot(0)
    assert np.array_equal(a.puck_xy, b.puck_xy) and np.array_equal(a.robot_xy, b.robot_xy)
    assert np.array_equal(fast.robot_velocities(), slow.robot_velocities())


def test_sleeping_is_off_by_default() -> None:
    """As in the code (World(gravity, false), allowSleep = false): no body ever sleeps."""
    sim = Simulation(wander_config(**{"robots.count": 3}), seed=5)
    assert sim.config.physics.sleep_time == 0.0
    for _ in range(10):
        sim.step(25)
        pucks, robots = _physics(sim).sleeping()
        assert not pucks.any() and not robots.any()


def test_resting_pucks_sleep_and_wake_when_pushed() -> None:
    """Sleeping, when opted in (``physics.sleep_time`` > 0), freezes idle pucks only: a
    robot driving into a sleeping puck wakes it and pushes it as before."""
    cfg = wander_config(**{"robots.count": 1, "layout.pucks": [[0.0, 0.0, "red"]],
                           "layout.robots": [[-40.0, 0.0, 0.0]], "physics.sleep_time": 0.5})
    world = _physics(Simulation(cfg, seed=0))
    for _ in range(30):  # 2 s with the robot at rest: the puck falls asleep
        world.step()
    assert world.sleeping()[0][0]
    world.set_drive(np.array([[1.0, 0.0]]))
    for _ in range(60):
        world.step()
    assert world.snapshot(0).puck_xy[0, 0] > 10.0, "the pushed puck must move"
    awake = _physics(Simulation(cfg.with_overrides({"physics.sleep_time": 0.0}), seed=0))
    for _ in range(30):
        awake.step()
    assert not awake.sleeping()[0][0]


def test_batch_snapshot_follows_bodies_as_they_sleep_and_wake() -> None:
    """Chipmunk reorders its body list as bodies sleep and wake; rows are found by id
    (sleeping opted in)."""
    sim = Simulation(wander_config(**{"robots.count": 3, "physics.sleep_time": 0.5}), seed=5)
    seen_asleep = 0
    orders = set()
    for _ in range(20):
        sim.step(25)
        world = _physics(sim)
        seen_asleep += int(world.sleeping()[0].sum())
        order = world.engine_order().tolist()
        assert sorted(order) == list(range(world.body_count()))  # each body once
        orders.add(tuple(order))
        fast, slow = world.snapshot(1), world.snapshot_slow(1)
        for name in ("puck_xy", "robot_xy", "robot_heading", "puck_colour"):
            assert np.array_equal(getattr(fast, name), getattr(slow, name)), name
    assert seen_asleep > 0
    assert len(orders) > 1, "the batch order should change as bodies sleep and wake"


@pytest.mark.parametrize("field", ["physics.sleep_time", "physics.sleep_speed"])
def test_negative_sleep_settings_are_refused(field: str) -> None:
    from patchsort.config import ConfigError

    with pytest.raises(ConfigError, match=field.split(".")[1]):
        wander_config(**{field: -1.0})


@pytest.mark.parametrize("substeps", [1, 2])
@pytest.mark.parametrize("angular", [5.0, 12.0])
def test_settled_speeds_hold_when_angular_and_linear_damping_differ(angular: float,
                                                                    substeps: int) -> None:
    """The angular-damping correction scales the damping only, not the torque's push."""
    world = _lone_robot(**{"physics.angular_damping": angular,
                           "physics.engine_substeps": substeps})
    assert abs(_settle(world, (0.0, 1.0), 60)[2] - 1.46) < 0.02
    world = _lone_robot(**{"physics.angular_damping": angular,
                           "physics.engine_substeps": substeps})
    assert abs(_settle(world, (1.0, 0.0), 30)[0] - 20.0) < 0.2
