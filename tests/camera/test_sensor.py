"""The sensor (``camera.sensor``): label images -> percepts, with scipy as the oracle of the
compiled kernels."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage

from patchsort.camera.calibration import Calibration
from patchsort.camera.sensor import Sensor, blob_ids
from patchsort.config import Config
from patchsort.labels import FLOOR, MASKED, PUCK0, ROBOT, WALL
from patchsort.percept import Percept
from patchsort.simulation import Simulation
from patchsort.world.bodies import RobotGeometry
from patchsort.world.state import WorldState

EIGHT = np.ones((3, 3), dtype=int)


@pytest.fixture(scope="module")
def sensor() -> Sensor:
    return Sensor(Config.paper())


def random_labels(rng: np.random.Generator, n: int, shape: tuple[int, int]) -> np.ndarray:
    """Clumpy random label images: smoothed noise thresholded into every label code."""
    noise = ndimage.uniform_filter(rng.random((n, *shape)), size=(1, 3, 3))
    noise = (noise - noise.min()) / (np.ptp(noise) + 1e-12)
    codes = np.array([0, 1, 2, 3, PUCK0, PUCK0 + 1, PUCK0 + 2], dtype=np.uint8)
    labels = codes[np.minimum((noise * len(codes) * rng.uniform(0.6, 1.4)).astype(int),
                              len(codes) - 1)]
    flip = rng.random(labels.shape) < 0.05  # salt: single-pixel blobs and diagonal joins
    labels[flip] = codes[rng.integers(0, len(codes), flip.sum())]
    return labels


def laden_by_hand(labels: np.ndarray, cal: Calibration) -> bool:
    """The percept's rule: one colour on more than half of the gripper-centre pixels."""
    grip = labels.ravel()[cal.gripper_centre]
    return any(2 * (grip == PUCK0 + k).sum() > len(grip) for k in range(len(cal.colours)))


def test_blob_finder_agrees_with_scipy(sensor: Sensor) -> None:
    """Property test: the same 8-connected components as ``scipy.ndimage.label``, the same
    pixel counts and ground areas, on random label images. A laden frame (the code's crop)
    is labelled above the gripper rows only: the oracle labels it with those rows cut off."""
    cal = sensor.calibration
    grip_top = int(np.flatnonzero(cal.gripper_rows)[0])
    rng = np.random.default_rng(11)
    laden_seen = unladen_seen = 0
    for batch in range(6):
        labels = random_labels(rng, 3, cal.shape)
        # one frame per batch carries: its gripper-centre sample shows one puck colour
        labels[0].ravel()[cal.gripper_centre] = PUCK0 + batch % 3
        ids = blob_ids(labels, cal)
        percepts = sensor.percepts(labels)
        for m in range(len(labels)):
            blobs = percepts[m].blobs
            seen = labels[m].copy()
            if laden_by_hand(labels[m], cal):
                laden_seen += 1
                assert percepts[m].carrying is not None
                seen[grip_top:] = FLOOR  # nothing of these rows is labelled
                assert not ids[m].reshape(cal.shape)[grip_top:].any()
                assert all(b.row < grip_top for b in blobs)
            else:
                unladen_seen += 1
            n_scipy = 0
            for k in range(3):
                comp, n = ndimage.label(seen == PUCK0 + k, structure=EIGHT)
                n_scipy += n
                for c in range(1, n + 1):
                    mine = np.unique(ids[m][comp == c])
                    assert len(mine) == 1 and mine[0] > 0  # one blob, not split
                    blob = blobs[mine[0] - 1]
                    assert blob.colour == k and blob.pixels == (comp == c).sum()
                    assert blob.area == pytest.approx(cal.ground_area[comp == c].sum())
                    rows, cols = np.nonzero(comp == c)
                    assert (blob.row, blob.col) == pytest.approx((rows.mean(), cols.mean()))
            assert len(blobs) == n_scipy  # and none merged
    assert laden_seen >= 6 and unladen_seen >= 6


def test_near_robot_agrees_with_a_distance_transform(sensor: Sensor) -> None:
    cal = sensor.calibration
    rng = np.random.default_rng(5)
    for _ in range(4):
        labels = random_labels(rng, 2, cal.shape)
        ids = blob_ids(labels, cal)
        for m, p in enumerate(sensor.percepts(labels)):
            dist = ndimage.distance_transform_edt(labels[m] != ROBOT)
            for k, blob in enumerate(p.blobs, start=1):
                near = dist[ids[m] == k].min() <= cal.robot_filter_px
                assert blob.near_robot == near


def test_counts_agree_with_numpy(sensor: Sensor) -> None:
    cal = sensor.calibration
    labels = random_labels(np.random.default_rng(2), 3, cal.shape)
    for m, p in enumerate(sensor.percepts(labels)):
        lab = labels[m].ravel()
        for k in range(3):
            assert p.bz[k] == pytest.approx((lab[cal.bz_index] == PUCK0 + k).mean())
        assert p.wall_left == (lab[cal.wall_left] == WALL).sum()
        assert p.wall_right == (lab[cal.wall_right] == WALL).sum()
        assert p.robot_left == (lab[cal.robot_left] == ROBOT).sum()
        assert p.robot_right == (lab[cal.robot_right] == ROBOT).sum()
        assert p.robot_fraction == pytest.approx((lab == ROBOT).sum() / (lab != MASKED).sum())
        grip = lab[cal.gripper_centre]
        best = max(range(3), key=lambda k: (grip == PUCK0 + k).sum())
        expect = best if 2 * (grip == PUCK0 + best).sum() > len(grip) else None
        assert p.carrying == expect


def test_renderer_spans_give_the_same_percepts_as_a_full_scan() -> None:
    sim = Simulation(Config.paper().with_overrides({"robots.count": 5,
                                                    "controller.name": "wander"}), seed=4)
    sim.step(30)
    sensor = Sensor(sim.config)
    fast = sensor.sense(sim.state())
    slow = sensor.percepts(sensor.labels.copy())
    for a, b in zip(fast, slow, strict=True):
        assert np.array_equal(a.bz, b.bz) and a.blobs == b.blobs
        assert (a.robot_fraction, a.carrying, a.wall_left, a.robot_right) == (
            b.robot_fraction, b.carrying, b.wall_left, b.robot_right)


GEOM = RobotGeometry.from_config(Config.paper())


def test_simulation_percepts_and_carrying() -> None:
    held = GEOM.gripper_centre - 0.4  # resting at the back of the pocket
    cfg = Config.from_dict({"robots": {"count": 2}, "controller": {"name": "wander"},
                            "layout": {"pucks": [[held, 0.0, "green"], [30, 0, "red"]],
                                       "robots": [[0, 0, 0], [-40, 30, 90]]}})
    sim = Simulation(cfg, seed=1)
    percepts = sim.percepts()
    assert all(isinstance(p, Percept) for p in percepts) and len(percepts) == 2
    assert sim.carrying() == sim.carrying_truth() == [1, None]
    assert sim.sensor.labels.shape == (2, 120, 160)


def test_blob_bearing_and_distance(sensor: Sensor) -> None:
    st = WorldState(0, np.array([[30.0, 12.0]]), np.array([0]), np.zeros((1, 2)), np.zeros(1),
                    ("red", "green", "pink"))
    blob = sensor.sense(st)[0].blobs[0]
    assert blob.bearing == pytest.approx(np.arctan2(12, 30), abs=0.05)  # left is positive
    assert blob.distance == pytest.approx(np.hypot(30 - GEOM.camera_x, 12), rel=0.15)


def test_laden_frame_has_no_blob_of_the_carried_puck_and_keeps_the_cluster_ahead(
        sensor: Sensor) -> None:
    """As the code's colour-seek crops the gripper rows: carrying, the held puck is no
    blob; a cluster just ahead (reaching into the gripper rows) keeps the part above them;
    unladen, the same cluster is labelled whole."""
    cal = sensor.calibration
    grip_top = int(np.flatnonzero(cal.gripper_rows)[0])
    d = Config.paper().pucks.diameter + 0.05
    r = Config.paper().pucks.radius
    ahead = GEOM.gripper_centre + GEOM.gripper_radius + r  # touching the bow's front
    cluster = [(ahead, 0.0, 1), (ahead, d, 1), (ahead + d, d / 2, 1)]

    def state(pucks: list[tuple[float, float, int]]) -> WorldState:
        xy = np.array([(x, y) for x, y, _ in pucks])
        col = np.array([c for _, _, c in pucks])
        return WorldState(0, xy, col, np.zeros((1, 2)), np.zeros(1), ("red", "green", "pink"))

    free = sensor.sense(state(cluster))[0]
    assert free.carrying is None and len(free.blobs) == 1
    whole = free.blobs[0]
    assert whole.touches_gripper  # its lowest pixels are in the gripper rows
    laden = sensor.sense(state([(GEOM.gripper_centre - 0.4, 0.0, 1), *cluster]))[0]
    assert laden.carrying == 1
    assert len(laden.blobs) == 1  # the cluster, cropped; the carried puck is none
    part = laden.blobs[0]
    assert part.colour == 1 and 0 < part.pixels < whole.pixels and part.row < grip_top
    rows = np.nonzero(sensor.labels[0] == PUCK0 + 1)[0]
    assert (rows >= grip_top).any()  # the carried puck and the cluster's foot are imaged ...
    assert part.pixels == (rows < grip_top).sum()  # ... but only what lies above is a blob


def test_no_robots_no_percepts_and_a_robot_subset_is_measured_in_order() -> None:
    empty = Simulation(Config.paper().with_overrides({"robots.count": 0}), seed=1)
    assert empty.percepts() == []
    sim = Simulation(Config.paper().with_overrides({"robots.count": 4}), seed=2)
    sim.step(5)
    full = Sensor(sim.config).sense(sim.state())
    sub = Sensor(sim.config)
    assert sub.sense(sim.state(), []) == []
    assert repr(sub.sense(sim.state(), [3, 1])) == repr([full[3], full[1]])


def test_sensor_render_matches_render_labels_and_follows_changed_colours() -> None:
    """The sensor calls the kernel directly with the arrays it keeps; its frames are
    ``render_labels``' for every robot and for a subset, and a state whose colours are a
    writable array changed in place between renders is drawn with the new colours (only a
    read-only array, as a trial's snapshots share, is taken to stay the same)."""
    from patchsort.camera.render import render_labels

    sim = Simulation(Config.paper().with_overrides({"controller.name": "wander"}), seed=5)
    sim.step(40)
    st = sim.state()
    assert not st.puck_colour.flags.writeable and st.puck_colour is sim.state().puck_colour
    sensor = Sensor(sim.config)

    def reference(state: WorldState, which: list[int]) -> np.ndarray:
        pose = np.column_stack([state.robot_xy, state.robot_heading])
        return render_labels(sensor.tables, pose[which], np.array(which), state.puck_xy,
                             state.puck_colour, pose)

    assert np.array_equal(sensor.render(st), reference(st, [0, 1, 2]))
    assert np.array_equal(sensor.render(st, [2, 0])[[2, 0]], reference(st, [2, 0]))
    colours = st.puck_colour.copy()  # writable
    mine = WorldState(st.step, st.puck_xy, colours, st.robot_xy, st.robot_heading,
                      st.colours)
    before = sensor.render(mine).copy()
    colours[:] = (colours + 1) % len(st.colours)
    after = sensor.render(mine)
    assert np.array_equal(after, reference(mine, [0, 1, 2]))
    assert not np.array_equal(after, before)
