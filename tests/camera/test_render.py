"""Renderer: occlusion, own gripper and held puck, culling against the brute-force oracle,
determinism, golden label images, the paper's thresholds."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from patchsort.camera.cache import camera_for
from patchsort.camera.render import render_labels
from patchsort.camera.sensor import Sensor
from patchsort.config import Config
from patchsort.control.behaviours import match_thresholds
from patchsort.labels import MASKED, PUCK0, ROBOT, WALL
from patchsort.simulation import controller_facts
from patchsort.world.bodies import RobotGeometry

from .conftest import config, scene

GOLDEN = Path(__file__).parent / "golden"


def test_puck_behind_a_robot_is_invisible(sensor: Sensor, front: float) -> None:
    seen = sensor.sense(scene([(60.0, 0.0, 0)]))[0]
    assert seen.blobs and seen.blobs[0].pixels > 5
    hidden = scene([(60.0, 0.0, 0)], robots=[(0, 0, 0), (40.0, 0.0, np.pi / 2)])
    sensor.sense(hidden)
    assert not (sensor.labels[0] == PUCK0).any()
    assert (sensor.labels[0] == ROBOT).sum() > 300


def test_robot_in_front_of_the_rim_hides_the_rim(sensor: Sensor) -> None:
    near_rim = [(60.0, 0.0, 0.0)]  # the rim is at x = 88.5, 22 cm ahead of the camera
    sensor.sense(scene(robots=near_rim))
    centre = sensor.labels[0][:, 70:90]
    assert (centre == WALL).sum() > 100
    sensor.sense(scene(robots=[*near_rim, (76.0, 0.0, np.pi / 2)]))
    centre = sensor.labels[0][:, 70:90]
    assert (centre == WALL).sum() == 0
    assert (centre == ROBOT).sum() > 500


GEOM = RobotGeometry.from_config(Config.paper())
#: a puck resting at the back of the pocket (against the arc; the pocket's centre is
#: ``gripper_centre``, and a puck inside it has its centre within R - r = 0.45 of there)
HELD_X = GEOM.gripper_centre - 0.4


def test_own_body_and_gripper_are_invisible_a_held_puck_is_visible(sensor: Sensor) -> None:
    empty = sensor.sense(scene())[0]
    assert empty.blobs == () and empty.carrying is None
    assert not (sensor.labels[0] == ROBOT).any()  # not its own hull, nor its gripper
    held = sensor.sense(scene([(HELD_X, 0.0, 2)]))[0]
    assert held.carrying == 2
    # the held puck shows in the label image (through the gripper's hole, at the sample) ...
    lab = sensor.labels[0].ravel()
    assert (lab[sensor.calibration.gripper_centre] == PUCK0 + 2).all()
    assert (lab == PUCK0 + 2).sum() >= len(sensor.calibration.gripper_centre)
    # ... but a laden frame labels blobs above the gripper rows only: it is no blob
    assert held.blobs == ()


@pytest.mark.parametrize("colour", [0, 1, 2])
def test_camera_reads_the_held_puck_at_the_gripper_centre_sample(sensor: Sensor,
                                                                 colour: int) -> None:
    """Wherever a puck sits in the pocket (centre within R - r of the pocket's centre: the
    arc keeps it there) it covers the gripper-centre sample: carrying is its colour; with
    the pocket empty nothing is carried, even with pucks just outside the pocket's mouth."""
    slack = GEOM.gripper_radius - Config.paper().pucks.radius
    assert slack > 0
    places = [(GEOM.gripper_centre, 0.0)] + [
        (GEOM.gripper_centre + slack * np.cos(a), slack * np.sin(a))
        for a in np.radians(np.arange(0.0, 360.0, 30.0))]
    for x, y in places:
        assert GEOM.holds(x, y)
        p = sensor.sense(scene([(x, y, colour)]))[0]
        assert p.carrying == colour, (x, y)
    # empty pocket: a puck beyond the bow's front (not held) or beside the mouth
    outside = GEOM.gripper_centre + GEOM.gripper_radius + Config.paper().pucks.radius
    for x, y in [(outside, 0.0), (GEOM.gripper_centre, 8.0), (outside + 10.0, 0.0)]:
        assert not GEOM.holds(x, y)
        p = sensor.sense(scene([(x, y, colour)]))[0]
        assert p.carrying is None, (x, y)
    assert sensor.sense(scene())[0].carrying is None


def test_robots_see_each_other_sky_is_masked(sensor: Sensor) -> None:
    sensor.sense(scene(robots=[(0, 0, 0), (30, 0, np.pi)]))
    a, b = sensor.labels
    assert (a == ROBOT).sum() > 200 and (b == ROBOT).sum() > 200
    assert (a[:40] == MASKED).mean() > 0.8  # above the horizon and over the rim


def random_scene(rng: np.random.Generator, near: bool) -> tuple[np.ndarray, np.ndarray,
                                                                np.ndarray]:
    n = int(rng.integers(2, 6))
    spread = 25 if near else 70
    rob = np.column_stack([rng.uniform(-spread, spread, n), rng.uniform(-40, 40, n),
                           rng.uniform(-np.pi, np.pi, n)])
    p = int(rng.integers(1, 40))
    c, s = np.cos(rob[0, 2]), np.sin(rob[0, 2])
    local = np.column_stack([rng.uniform(-5, 45, p), rng.uniform(-30, 30, p)])
    if near:
        local[0] = (HELD_X, 0.0)  # in robot 0's gripper
    pucks = rob[0, :2] + local @ np.array([[c, s], [-s, c]])
    return rob, pucks, rng.integers(0, 3, p)


@pytest.mark.parametrize("width, pucks", [(80, {}), (160, {}), (320, {}),
                                          (160, {"colour_diameter": 4.6})])
def test_culling_agrees_with_brute_force(width: int, pucks: dict[str, float]) -> None:
    """The renderer's image boxes and ground-range tests drop no pixel a ray would hit,
    with whole pucks and with the real pucks' coloured disc (``pucks.colour_diameter``)."""
    cfg = Config.from_dict({"camera": {"width": width, "height": width * 3 // 4},
                            "pucks": pucks})
    tables = camera_for(cfg).render_tables
    rng = np.random.default_rng(7 if pucks else width)
    for trial in range(40 if not pucks else 20):
        rob, pucks, colour = random_scene(rng, near=trial % 2 == 0)
        own = np.arange(len(rob))
        fast = render_labels(tables, rob, own, pucks, colour, rob)
        slow = render_labels(tables, rob, own, pucks, colour, rob, brute=True)
        assert np.array_equal(fast, slow), trial


def test_same_state_renders_the_same_bytes() -> None:
    rng = np.random.default_rng(3)
    rob, pucks, colour = random_scene(rng, near=True)
    a = Sensor(Config.paper())
    b = Sensor(Config.paper())
    first = render_labels(a.tables, rob, np.arange(len(rob)), pucks, colour, rob)
    again = render_labels(b.tables, rob, np.arange(len(rob)), pucks, colour, rob)
    assert first.tobytes() == again.tobytes()


GOLDEN_SCENES = {
    "cluster_ahead": scene([(20.0, 0.0, 0), (20.0, 6.4, 0), (26.0, -3.0, 1), (40.0, 15.0, 2),
                            (9.5, 0.0, 1)], robots=[(0, 0, 0), (45.0, -20.0, 2.0)]),
    "near_rim": scene([(70.0, 10.0, 2), (80.0, -20.0, 0)],
                      robots=[(60.0, 0.0, 0.3), (75.0, 25.0, -1.0), (-20.0, 0.0, 0.0)]),
    "crowd": scene([(x, y, (i % 3)) for i, (x, y) in enumerate(
        [(-30, 10), (-20, -15), (-10, 30), (0, -35), (10, 5), (25, 20), (35, -10), (50, 40)])],
        robots=[(-40.0, 0.0, 0.2), (15.0, 15.0, -2.5), (5.0, -20.0, 1.4), (40.0, 25.0, 3.0)]),
}


@pytest.mark.parametrize("name", sorted(GOLDEN_SCENES))
@pytest.mark.parametrize("width", [80, 160])
def test_golden_label_images(name: str, width: int) -> None:
    """Fixed scenes' label images, stored and compared exactly. Regenerate after an
    intended change with ``PATCHSORT_REGEN_GOLDEN=1 pytest tests/camera``."""
    sensor = Sensor(config(width=width, height=width * 3 // 4))
    labels = sensor.render(GOLDEN_SCENES[name])
    path = GOLDEN / f"{name}_{width}.npy"
    if os.environ.get("PATCHSORT_REGEN_GOLDEN"):
        np.save(path, labels)
    assert np.array_equal(labels, np.load(path))


# ---- the paper's thresholds (SPEC 3) -------------------------------------------------


@pytest.mark.parametrize("width", [160, 320])
def test_thresholds_follow_the_paper_rule(width: int) -> None:
    cfg = config(width=width, height=width * 3 // 4)
    sensor = Sensor(cfg)
    tau_match, tau_no_match = match_thresholds(cfg, controller_facts(cfg))
    t = camera_for(cfg).thresholds
    assert t.consistent and tau_no_match == pytest.approx(2 * tau_match)
    # one puck wholly inside BZ exceeds tau_match (a spread of placements, rendered)
    single = t.single_inside[:: max(1, len(t.single_inside) // 25)]
    for x, y in single:
        p = sensor.sense(scene([(x, y, 0)]))[0]
        assert p.bz[0] > tau_match
    # a single puck anywhere does not exceed tau_no_match
    for x in np.arange(8.0, 26.0, 0.5):
        for y in np.arange(-6.0, 6.1, 1.0):
            p = sensor.sense(scene([(x, y, 1)]))[0]
            assert p.bz[1] <= tau_no_match
    # two touching pucks wholly inside BZ do
    assert len(t.pair_inside) > 0
    for (x1, y1), (x2, y2) in t.pair_inside:
        assert np.hypot(x1 - x2, y1 - y2) == pytest.approx(6.3)
        p = sensor.sense(scene([(x1, y1, 2), (x2, y2, 2)]))[0]
        assert p.bz[2] > tau_no_match


def test_a_pair_met_end_on_can_exceed_tau_no_match(sensor: Sensor) -> None:
    """The end-on bound (``p2_line_max``): two touching pucks in line with the robot's axis
    never fit wholly inside BZ, yet somewhere on the approach they exceed tau_no_match (so
    a turning cycle can spare such a pair), and never beyond ``p2_line_max``."""
    cfg = Config.paper()
    t = camera_for(cfg).thresholds
    d = cfg.pucks.diameter
    seen = [sensor.sense(scene([(x, 0.0, 1), (x + d, 0.0, 1)]))[0].bz[1]
            for x in np.arange(10.0, 24.0, 0.25)]
    assert max(seen) > t.tau_no_match
    assert max(seen) <= t.p2_line_max + 0.01


def test_default_thresholds_and_config_overrides() -> None:
    tau, no = match_thresholds(Config.paper(), controller_facts(Config.paper()))
    t = camera_for(Config.paper()).thresholds
    # the middle of the paper rule's interval, with our end-on pair bound (SPEC 3)
    lo, hi = t.p1_max / 2, min(t.p1_inside, t.p2_inside / 2, t.p2_line_max / 2)
    assert t.consistent and lo <= tau < hi and tau == pytest.approx((lo + hi) / 2)
    assert no == pytest.approx(2 * tau)
    # at the default camera and gripper: 0.197 / 0.395, below the authors' 0.25 / 0.5
    assert tau == pytest.approx(0.197, abs=0.003)
    cfg = Config.paper().with_overrides({"controller.colour_back_up.tau_match": 0.25})
    assert match_thresholds(cfg, controller_facts(cfg)) == (0.25, 0.5)
    cfg = cfg.with_overrides({"controller.colour_back_up.tau_no_match": 0.7})
    assert match_thresholds(cfg, controller_facts(cfg)) == (0.25, 0.7)


def test_camera_below_the_rim_top_sees_the_rim_above_its_horizon() -> None:
    sensor = Sensor(config(mount_height=4.0))  # the rim is 5 high
    sensor.sense(scene(robots=[(50.0, 0.0, 0.0)]))
    cal = sensor.calibration
    above = ~cal.has_ground & cal.valid & (cal.ray[..., 0] > 0)
    assert (sensor.labels[0][above] == WALL).sum() > 100
    far = scene(robots=[(-80.0, 0.0, np.pi)])  # rim 8.5 cm away: above the horizon too
    assert (Sensor(config(mount_height=4.0)).render(far)[0][above] == WALL).any()


def test_culling_agrees_with_brute_force_for_a_low_tilted_camera() -> None:
    tables = camera_for(config(mount_height=3.0, pitch_deg=-10.0)).render_tables
    rng = np.random.default_rng(9)
    for trial in range(20):
        rob, pucks, colour = random_scene(rng, near=trial % 2 == 0)
        own = np.arange(len(rob))
        assert np.array_equal(render_labels(tables, rob, own, pucks, colour, rob),
                              render_labels(tables, rob, own, pucks, colour, rob, brute=True))


def rim_poses(rng: np.random.Generator, n: int) -> np.ndarray:
    """Observer poses all over the table, half of them within a few cm of the rim (some
    just outside it), headings uniform."""
    ec, er = 33.0, 55.5
    x = rng.uniform(-ec - er, ec + er, n)
    y = rng.uniform(-er, er, n)
    near = rng.random(n) < 0.5  # push these to the rim along the outward normal
    dx = np.abs(x) - ec
    cx = np.where(dx > 0, np.sign(x) * ec, x)
    d = np.hypot(x - cx, y) + 1e-9
    to = er + rng.uniform(-4.0, 0.3, n)
    x = np.where(near, cx + (x - cx) / d * to, x)
    y = np.where(near, y / d * to, y)
    return np.column_stack([x, y, rng.uniform(-np.pi, np.pi, n)])


@pytest.mark.parametrize("overrides", [{}, {"width": 80, "height": 60},
                                       {"width": 320, "height": 240},
                                       {"mount_height": 3.0, "pitch_deg": -10.0}])
def test_rim_tiles_agree_with_the_pixel_test(overrides: dict[str, object]) -> None:
    """The tiled rim test labels the floor exactly as testing every floor pixel does, on
    many poses, near the rim and off the table too (no objects: background only)."""
    tables = camera_for(config(**overrides)).render_tables
    rng = np.random.default_rng(17)
    poses = rim_poses(rng, 600)
    none = np.zeros((0, 2))
    tiled = render_labels(tables, poses, np.full(len(poses), -1), none, np.zeros(0, int),
                          poses[:0])
    pixels = render_labels(tables, poses, np.full(len(poses), -1), none, np.zeros(0, int),
                           poses[:0], brute=True)
    assert (tiled == WALL).any() and tiled.tobytes() == pixels.tobytes()


def test_renderer_counts_agree_with_a_full_scan() -> None:
    """The zone, BZ, gripper, ROBOT and active counts the renderer keeps while drawing are
    those a scan of the finished label image finds."""
    from patchsort.camera import measure as ms

    cal = camera_for(Config.paper()).calibration
    tables = camera_for(Config.paper()).render_tables
    rng = np.random.default_rng(23)
    for trial in range(30):
        rob, pucks, colour = random_scene(rng, near=trial % 2 == 0)
        rob[1:] = rim_poses(rng, len(rob) - 1) if trial % 3 == 0 else rob[1:]
        n = len(rob)
        counts = np.empty((n, ms.N_FIXED + 2 * len(cal.colours)), dtype=np.int64)
        labels = render_labels(tables, rob, np.arange(n), pucks, colour, rob, counts=counts)
        scanned = np.empty_like(counts)
        ms.scan_frames(labels.reshape(n, -1), cal.height, cal.width, cal.zones, scanned,
                       np.empty((n, cal.height, 4), dtype=np.int32))
        cols = list(range(ms.C_BLOBS)) + list(range(ms.N_FIXED, counts.shape[1]))
        assert np.array_equal(counts[:, cols], scanned[:, cols]), trial


@pytest.mark.parametrize("overrides", [{}, {"width": 80, "height": 60},
                                       {"mount_height": 3.0, "pitch_deg": -10.0}])
def test_puck_boxes_hold_every_hit_all_round_the_camera(overrides: dict[str, object]) -> None:
    """Pucks at every bearing (behind and beside the camera, at the rim of the field of
    view) and distance, one robot to each side: culled frames equal brute-force ones."""
    cal = camera_for(config(**overrides)).calibration
    tables = camera_for(config(**overrides)).render_tables
    rng = np.random.default_rng(31)
    for trial in range(12):
        n = 60
        bearing = rng.uniform(-np.pi, np.pi, n)
        dist = np.exp(rng.uniform(np.log(3.5), np.log(120.0), n))
        pucks = np.column_stack([cal.camera_x + dist * np.cos(bearing), dist * np.sin(bearing)])
        rob = np.array([[0.0, 0.0, 0.0], [rng.uniform(-5, 30), rng.uniform(12, 30), 1.0],
                        [rng.uniform(-5, 30), -rng.uniform(12, 30), -2.0]])
        colour = rng.integers(0, 3, n)
        fast = render_labels(tables, rob[:1], np.zeros(1, int), pucks, colour, rob)
        slow = render_labels(tables, rob[:1], np.zeros(1, int), pucks, colour, rob,
                             brute=True)
        assert np.array_equal(fast, slow), trial


def test_the_kernels_read_the_render_params_record_of_the_typed_tuple() -> None:
    """``param_record`` is ``params`` field for field (names, order, int or float, values):
    the kernels read the record by the names of ``RenderParams``."""
    from patchsort.camera.render_tables import RenderParams

    t = camera_for(Config.paper()).render_tables
    rec = t.param_record
    assert rec.shape == (1,) and rec.dtype.names == RenderParams._fields
    assert rec.dtype["height"] == np.int64 and rec.dtype["camera_x"] == np.float64
    assert tuple(rec[0].tolist()) == tuple(t.params)
