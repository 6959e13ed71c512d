"""Local maps from rendered frames: the kernel against a plain transcription of the code's
loop (LocalMap.extractOccupancy), a robot facing a wall, a held puck, another robot, and the
percepts' optional map."""

from __future__ import annotations

import math

import numpy as np
import pytest

from patchsort import Config, Simulation
from patchsort.camera.calibration import Calibration, _pocket
from patchsort.camera.occupancy import build_local_map, build_local_maps
from patchsort.camera.sensor import Sensor
from patchsort.control.base import Controller
from patchsort.control.registry import register_controller
from patchsort.control.vfh import VFHParams, VFHPlus, steer_to, vfh_plus
from patchsort.labels import FLOOR, MASKED, PUCK0, ROBOT, WALL
from patchsort.localmap import NOTHING, LocalMap, MapGrid
from patchsort.percept import Percept
from patchsort.world.bodies import RobotGeometry

from .conftest import scene

CONFIG = Config.paper()
GEOM = RobotGeometry.from_config(CONFIG)
END_WALL = CONFIG.table.end_centre + CONFIG.table.end_radius  # x of the rim on the axis


@pytest.fixture(scope="module")
def mapper() -> Sensor:
    return Sensor(CONFIG, local_map=True)


def oracle(labels: np.ndarray, cal: Calibration, config: Config) -> np.ndarray:
    """The code's loop, pixel by pixel: every calibrated pixel (ground point inside the
    window, not the gripper hole) not MASKED writes its label's code into its cell."""
    v = config.controller.vfh
    grid = MapGrid.build(v.cell_size, v.map_forward, v.map_side, cal.camera_x)
    _, hole = _pocket(config, GEOM, cal.ray)
    occ = np.full(grid.shape, NOTHING, dtype=np.uint8)
    for col in range(cal.width):
        for row in range(cal.height):
            if not cal.has_ground[row, col] or hole[row, col]:
                continue
            x = cal.ground[row, col, 0] - cal.camera_x
            y = cal.ground[row, col, 1]
            if not (0.0 <= x <= v.map_forward and abs(y) <= v.map_side):
                continue
            label = int(labels[row, col])
            if label == MASKED:
                continue
            i = int(0.5 + (v.map_side - y) / v.cell_size)
            j = int(0.5 + x / v.cell_size)
            occ[i, j] = label  # a cell holds the label code of the pixel that wrote it
    return occ


def rendered_frames() -> np.ndarray:
    """Label images of a seeded trial on its way (pucks, walls, robots in view)."""
    sim = Simulation(CONFIG.with_overrides({"robots.count": 4}), seed=11)
    frames = []
    for _ in range(3):
        sim.percepts()
        frames.append(sim.sensor.labels.copy())
        sim.step(40)
    return np.concatenate(frames)


def test_kernel_agrees_with_the_codes_loop_on_rendered_frames(mapper: Sensor) -> None:
    """Pixel order matters (a cell keeps its last pixel's label): a row-major scan differs
    from the code's column-major one in a few cells of most of these frames."""
    frames = rendered_frames()
    assert mapper.map_tables is not None
    maps = build_local_maps(frames, mapper.map_tables)
    seen = set()
    for labels, m in zip(frames, maps, strict=True):
        expected = oracle(labels, mapper.calibration, CONFIG)
        np.testing.assert_array_equal(m.occupancy, expected)
        seen |= set(np.unique(expected).tolist())
    assert {NOTHING, WALL, ROBOT} <= seen and max(seen) >= PUCK0


def test_kernel_agrees_with_the_codes_loop_where_labels_are_masked(mapper: Sensor) -> None:
    """Any label image (a real camera's segmentation may mask pixels the renderer never
    does): a MASKED pixel writes nothing, so its cell keeps an earlier pixel's label."""
    rng = np.random.default_rng(3)
    labels = rng.choice([FLOOR, WALL, ROBOT, MASKED, PUCK0, PUCK0 + 2], p=[0.3, 0.1, 0.1,
                        0.4, 0.05, 0.05], size=(2, *mapper.calibration.shape)).astype(np.uint8)
    assert mapper.map_tables is not None
    for frame, m in zip(labels, build_local_maps(labels, mapper.map_tables), strict=True):
        np.testing.assert_array_equal(m.occupancy, oracle(frame, mapper.calibration, CONFIG))


def wall_view(mapper: Sensor, x: float, heading: float) -> LocalMap:
    mapper.sense(scene(robots=[(x, 0.0, heading)]))
    assert mapper.map_tables is not None
    return build_local_map(mapper.labels[0], mapper.map_tables)


def test_robot_facing_a_wall_sees_it_at_its_base_and_turns_away(mapper: Sensor) -> None:
    ahead = END_WALL - (72.0 + GEOM.camera_x)  # the rim 12.8 cm ahead of the camera
    square = wall_view(mapper, 72.0, 0.0)
    x, y = square.obstacles()
    assert (square.occupancy == WALL).sum() == x.size > 100
    # the nearest wall cells lie at the rim's base (within a cell), none nearer
    assert np.hypot(x, y).min() == pytest.approx(ahead, abs=square.grid.cell)
    p = VFHParams.from_config(CONFIG)
    # turned 0.4 rad left, the rim runs off to the right: VFH+ turns further left
    for heading, sign in ((0.4, 1), (-0.4, -1)):
        chosen = vfh_plus(wall_view(mapper, 72.0, heading), 0.0, p)
        assert chosen is not None and sign * chosen > math.radians(30)
    # squarely 9.8 cm from the rim nothing ahead is free: a slow turn to the freer side
    close = wall_view(mapper, 75.0, 0.0)
    assert vfh_plus(close, 0.0, p) is None
    assert VFHPlus(p).steer(close, 0.0) == steer_to(None, close.freer_side())
    # far from any wall the map is empty and the target is kept
    assert vfh_plus(wall_view(mapper, 0.0, 0.0), 0.3, p) == pytest.approx(0.3, abs=p.alpha)


def test_held_puck_is_no_obstacle_a_puck_ahead_is(mapper: Sensor) -> None:
    held = mapper.sense(scene([(GEOM.gripper_centre - 0.4, 0.0, 1)]))[0]
    assert held.carrying == 1 and held.local_map is not None
    assert (held.local_map.occupancy == NOTHING).all()
    ahead = mapper.sense(scene([(GEOM.camera_x + 15.0, 0.0, 1)]))[0]
    assert ahead.local_map is not None
    x, y = ahead.local_map.obstacles()
    assert x.size > 0 and (ahead.local_map.occupancy == PUCK0 + 1)[
        ahead.local_map.occupied()].all()
    assert 15.0 - CONFIG.pucks.radius - 1.0 <= np.hypot(x, y).min() <= 15.0
    assert ahead.local_map.obstacles(ignore_pucks=True)[0].size == 0


def test_another_robot_is_robot_cells_at_its_near_side(mapper: Sensor) -> None:
    other_x = GEOM.camera_x + 25.0  # its hull's centre 25 cm ahead, side on
    p = mapper.sense(scene(robots=[(0.0, 0.0, 0.0), (other_x, 0.0, math.pi / 2)]))[0]
    assert p.local_map is not None
    near = p.local_map.closest_robot()
    assert near is not None
    assert near[0] == pytest.approx(25.0 - GEOM.width / 2, abs=1.5) and abs(near[1]) < 2.0


def test_percepts_carry_maps_only_when_asked(mapper: Sensor) -> None:
    state = scene([(20.0, 5.0, 0)], robots=[(60.0, 0.0, 0.2), (0.0, 0.0, 0.0)])
    plain = Sensor(CONFIG).sense(state)
    mapped = mapper.sense(state)
    assert mapper.map_tables is not None
    expected = build_local_maps(mapper.labels, mapper.map_tables)
    for a, b, m in zip(plain, mapped, expected, strict=True):
        assert a.local_map is None and b.local_map is not None
        np.testing.assert_array_equal(b.local_map.occupancy, m.occupancy)
        assert a.blobs == b.blobs and a.carrying == b.carrying
        assert (a.wall_left, a.robot_right) == (b.wall_left, b.robot_right)
        np.testing.assert_array_equal(a.bz, b.bz)


class _VFHWander(Controller):
    """A test controller: VFH+ toward straight ahead on its percept's local map."""

    needs_local_map = True

    @property
    def behaviour(self) -> str:
        return "vfh_wander"

    def __init__(self, config: Config, rng: np.random.Generator) -> None:
        self.vfh = VFHPlus(VFHParams.from_config(config))
        self.maps = 0

    def act(self, percept: Percept | None) -> tuple[float, float]:
        assert percept is not None and percept.local_map is not None
        self.maps += 1
        return self.vfh.steer(percept.local_map, 0.0)


def test_simulation_builds_maps_for_a_controller_that_asks() -> None:
    register_controller("test_vfh_wander", _VFHWander, replace=True)
    sim = Simulation(CONFIG.with_overrides({"controller.name": "test_vfh_wander"}), seed=2)
    sim.step(5)
    assert all(c.maps == 5 for c in sim.controllers)  # type: ignore[attr-defined]
    paper = Simulation(CONFIG, seed=2)
    assert paper.sensor.map_tables is None
    assert all(p.local_map is None for p in paper.percepts())


def rim_clearance(x: float, y: float) -> float:
    """Distance of a point inside the stadium from its rim, cm."""
    t = CONFIG.table
    if abs(x) > t.end_centre:
        return t.end_radius - math.hypot(abs(x) - t.end_centre, y)
    return t.width / 2 - abs(y)


def test_a_robot_steered_by_vfh_turns_away_before_the_rim() -> None:
    """Closed loop, camera to physics: heading for the end rim from 36 cm, the VFH+ robot
    turns off before its centre comes within 10 cm of the rim; driven straight it hits."""
    register_controller("test_vfh_wander", _VFHWander, replace=True)
    paths = {}
    for name in ("test_vfh_wander", "wander"):
        sim = Simulation(CONFIG.with_overrides({
            "controller.name": name, "robots.count": 1, "pucks.per_colour": 0,
            "layout.robots": [[50.0, 10.0, 10.0]],
            "controller.wander.turn_probability": 0.0}), seed=1)
        path = []
        for _ in range(20):
            sim.step(1)
            st = sim.state()
            path.append((rim_clearance(*st.robot_xy[0]), float(st.robot_heading[0])))
        paths[name] = path
    assert min(c for c, _ in paths["test_vfh_wander"]) > 10.0
    assert abs(paths["test_vfh_wander"][-1][1] - math.radians(10.0)) > math.radians(60)
    assert min(c for c, _ in paths["wander"]) < GEOM.length / 2 + 1.0  # pressed on the rim
