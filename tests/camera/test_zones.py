"""Image regions defined on the floor (camera/zones.py): the paper's camera keeps its pixel
sets bit for bit, any other camera (size, aspect, lens file) sees the same floor, and a
held puck is never in BZ."""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numpy as np
import pytest

from patchsort.camera.calibration import Calibration, _pocket, build_calibration
from patchsort.camera.lens import KannalaBrandt, ocamcalib_from_kannala_brandt, write_ocamcalib
from patchsort.camera.sensor import Sensor
from patchsort.camera.zones import REFERENCE, angular_scale, reference_pixel
from patchsort.config import Config
from patchsort.labels import PUCK0
from patchsort.world.bodies import RobotGeometry
from patchsort.world.state import WorldState

from .conftest import config as cam_config

#: SHA-256 of the paper camera's pixel sets (``pixel_sets``) as the pixel-row rule of the
#: 4:3 camera gave them before BZ moved to the floor (commit 311b2ac): they must not move
PINNED = {
    (160, 120): "f3549dcb642fe76b233c00513b92aed1187258d818f8d2a7b0a0902f1e076f30",
    (80, 60): "d4a0fe605769794705876146e9bebbc013e154e8a0151030133d002c88136ef9",
    (320, 240): "873b8cd66ff96fec49182030fb781467d8066fe4ffe941e3ca8acd88a313f3a2",
}


def pixel_sets(cal: Calibration) -> str:
    """Digest of every pixel set and pixel distance the trials read."""
    h = hashlib.sha256()
    for name in ("bz_index", "wall_left", "wall_right", "robot_left", "robot_right",
                 "gripper_centre", "zones"):
        h.update(np.ascontiguousarray(getattr(cal, name)).tobytes())
    for name in ("visible", "has_ground", "gripper_rows"):
        h.update(np.packbits(getattr(cal, name)).tobytes())
    h.update(np.array([cal.robot_filter_px, cal.hysteresis_px, cal.meridian]).tobytes())
    return h.hexdigest()


@pytest.mark.parametrize("size", sorted(PINNED))
def test_the_paper_cameras_pixel_sets_are_pinned(size: tuple[int, int]) -> None:
    width, height = size
    assert pixel_sets(build_calibration(cam_config(width=width, height=height))) == PINNED[size]


@pytest.mark.parametrize("width", [80, 160, 320, 640])
def test_bz_of_the_paper_camera_is_its_pixel_rectangle(width: int) -> None:
    """The oracle: the code's rows 76-90 and 50 columns about the meridian, scaled with the
    resolution by the pixel edges (what the renderer used before BZ moved to the floor)."""
    cal = build_calibration(cam_config(width=width, height=width * 3 // 4))
    s, cb = width / 160, Config().controller.colour_back_up
    idx = np.arange(cal.height) + 0.5
    rows = (idx > cb.bz_row_start * s) & (idx <= (cb.bz_row_end + 1) * s)
    cols = np.abs(np.arange(cal.width) - cal.meridian) < cb.bz_width * s / 2
    assert np.array_equal(cal.bz, rows[:, None] & cols[None, :] & cal.valid)


def floor_of_pixels(cal: Calibration, mask: np.ndarray) -> np.ndarray:
    """Where the rays of ``mask``'s pixels meet the floor, relative to the camera."""
    ray = cal.ray[mask]
    t = cal.camera_height / -ray[:, 2]
    return np.stack([t * ray[:, 0], t * ray[:, 1]], axis=-1)


def check_same_floor(cal: Calibration) -> None:
    """BZ images the reference's floor: every BZ pixel's floor point is one the paper's
    camera sees inside its rectangle, and the floor BZ covers is the reference's (by the
    pixels' ground areas, within the pixels' own size at the rim)."""
    ref = build_calibration(Config())
    row, col = reference_pixel(floor_of_pixels(cal, cal.bz))
    cb = Config().controller.colour_back_up
    assert np.all((row > cb.bz_row_start - 0.5 - 1e-6) & (row <= cb.bz_row_end + 0.5 + 1e-6))
    assert np.all(np.abs(col - ref.meridian) < cb.bz_width / 2 + 1e-6)
    seen = cal.bz & cal.has_ground
    area = cal.ground_area[seen].sum() * cal.bz.sum() / seen.sum()
    ref_area = ref.ground_area[ref.bz & ref.has_ground].sum() * ref.bz.sum() / (
        ref.bz & ref.has_ground).sum()
    assert area == pytest.approx(ref_area, rel=0.03)  # 0.976-1.007 here; a row lost: 0.954


@pytest.mark.parametrize("width, height", [(1024, 768), (400, 250), (160, 128)])
def test_any_size_and_aspect_sees_the_same_bz_floor(width: int, height: int) -> None:
    cal = build_calibration(cam_config(width=width, height=height))
    assert cal.bz.sum() > 100
    check_same_floor(cal)


def held_puck(config: Config) -> WorldState:
    geom = RobotGeometry.from_config(config)
    x = geom.gripper_centre - (geom.gripper_radius - config.pucks.radius)  # pocket's back
    return WorldState(0, np.array([[x, 0.0]]), np.array([1]), np.zeros((1, 2)),
                      np.zeros(1), ("red", "green", "pink"))


def wide_lens_file(path: Path) -> Path:
    """A 1024 x 768 fisheye of our making (190 degrees, f = 250 px/rad, centred), written as
    the toolbox writes it: the 4:3 rule's rows, 76-90 scaled by 6.4, lay across its held
    puck (``test_a_held_puck_is_never_in_bz_and_its_colour_is_read`` checks they do)."""
    kb = KannalaBrandt(1024, 768, 250.0, -0.03, math.radians(190.0), (383.5, 511.5))
    write_ocamcalib(ocamcalib_from_kannala_brandt(kb), path)
    return path


@pytest.mark.parametrize("lens", ["paper", "wide 1024 x 768", "paper at 400 x 250"])
def test_a_held_puck_is_never_in_bz_and_its_colour_is_read(lens: str, tmp_path: Path) -> None:
    config = {"paper": lambda: cam_config(width=160, height=120),
              "wide 1024 x 768": lambda: cam_config(
                  width=1024, height=768, model="ocamcalib", fov_deg=190.0,
                  ocamcalib_file=str(wide_lens_file(tmp_path / "calib_results.txt"))),
              "paper at 400 x 250": lambda: cam_config(width=400, height=250)}[lens]()
    sensor = Sensor(config)
    cal = sensor.calibration
    _, hole = _pocket(config, RobotGeometry.from_config(config), cal.ray)
    assert not (cal.bz & hole).any()
    percept = sensor.sense(held_puck(config))[0]
    labels = sensor.labels[0]
    assert (labels == PUCK0 + 1).any() and not (labels[cal.bz] == PUCK0 + 1).any()
    assert percept.bz[1] == 0.0 and percept.carrying == 1
    if lens.startswith("wide"):  # where the pixel rows of the 4:3 rule would have put BZ
        s = cal.width / 160
        idx = np.arange(cal.height) + 0.5
        rows = (idx > 76 * s) & (idx <= 91 * s)
        cols = np.abs(np.arange(cal.width) - cal.meridian) < 25 * s
        assert (rows[:, None] & cols[None, :] & hole).sum() > 1000


def test_a_real_size_lens_file_of_another_aspect_loads(tmp_path: Path) -> None:
    """An OCamCalib file of 1920 x 1208 (the size the 4:3 rule refused): a wide fisheye of
    our making at that size, written as the toolbox writes it."""
    kb = KannalaBrandt(1920, 1208, 560.0, -0.03, math.radians(190.0), (640.0, 959.5))
    path = tmp_path / "calib_results.txt"
    write_ocamcalib(ocamcalib_from_kannala_brandt(kb), path)
    config = cam_config(width=1920, height=1208, model="ocamcalib", ocamcalib_file=str(path),
                        fov_deg=190.0)
    cal = build_calibration(config)
    check_same_floor(cal)
    scale = 560.0 / REFERENCE.focal  # the file's direct polynomial is a fit of the lens
    assert angular_scale(cal.lens) == pytest.approx(scale, rel=2e-3)
    assert cal.robot_filter_px == pytest.approx(10.0 * angular_scale(cal.lens))
    quarter = build_calibration(cam_config(  # the same file at a quarter size
        width=480, height=302, model="ocamcalib", ocamcalib_file=str(path), fov_deg=190.0))
    check_same_floor(quarter)
    assert quarter.robot_filter_px == pytest.approx(cal.robot_filter_px / 4, rel=1e-6)


def test_pixel_distances_are_angles() -> None:
    """colour_seek's two pixel distances scale with the lens's angular resolution: twice
    the pixels at twice the resolution, fewer with a shorter focal length; colour-seek
    reads the camera's value."""
    from patchsort.simulation import Simulation

    assert build_calibration(cam_config(width=320, height=240)).hysteresis_px == 20.0
    short = build_calibration(cam_config(width=160, height=120, focal=52.6))
    assert short.robot_filter_px == pytest.approx(10.0 * 52.6 / 56.6)
    sim = Simulation(Config.from_dict({"camera": {"width": 320, "height": 240},
                                       "controller": {"name": "seeker"}}), 1)
    assert sim.controllers[0].layer("colour_seek").hysteresis_px == 20.0  # type: ignore[attr-defined]


@pytest.mark.parametrize("sets, message", [
    ({"camera": {"pitch_deg": -40.0}}, "sees no part of a held puck's top"),
    ({"camera": {"pitch_deg": -60.0}}, "sees none of BZ's floor"),
    ({"controller": {"colour_back_up": {"bz_width": 1}}}, "bz_width: 1 px"),
    ({"camera": {"width": 4096, "height": 4096}}, "allowed at most 5,000,000"),
])
def test_a_camera_that_cannot_do_the_job_is_refused(sets: dict[str, object],
                                                    message: str) -> None:
    from patchsort.config import ConfigError

    with pytest.raises(ConfigError, match=message):
        build_calibration(Config.from_dict(sets))


def bz_floor_polygon() -> np.ndarray:
    """BZ's floor (K, 2), cm about the camera, built apart from ``camera.zones``: the
    reference rectangle's outline, 0.02 px apart, cast onto the floor through the paper's
    lens."""
    from patchsort.camera.calibration import robot_frame_rays
    from patchsort.camera.lens import lens_for

    cb, lens = Config().controller.colour_back_up, lens_for(REFERENCE)
    r0, r1 = cb.bz_row_start - 0.5, cb.bz_row_end + 0.5
    c0 = lens.projection.col0 - cb.bz_width / 2
    c1 = lens.projection.col0 + cb.bz_width / 2
    top, side = np.arange(c0, c1, 0.02), np.arange(r0, r1, 0.02)
    rows = np.concatenate([np.full_like(top, r0), side, np.full_like(top, r1), side[::-1]])
    cols = np.concatenate([top, np.full_like(side, c1), top[::-1], np.full_like(side, c0)])
    ray = robot_frame_rays(lens, rows, cols, math.radians(REFERENCE.pitch_deg))
    t = REFERENCE.mount_height / -ray[:, 2]
    return np.stack([t * ray[:, 0], t * ray[:, 1]], axis=-1)


def test_a_puck_wholly_inside_bz_lies_on_bz_s_floor() -> None:
    """tau_match's "wholly inside" test on a camera whose BZ is no pixel rectangle
    (pitched 20 degrees: its bounding box takes in floor BZ does not image) agrees with
    the floor polygon of BZ built apart, for every placement not within 0.05 cm of it."""
    from matplotlib.path import Path as Polygon

    from patchsort.camera.thresholds import RIM_POINTS, _inside
    from patchsort.camera.zones import reference_box

    config = cam_config(width=160, height=120, pitch_deg=20.0)
    cal = build_calibration(config)
    rows, cols = np.flatnonzero(cal.bz.any(axis=1)), np.flatnonzero(cal.bz.any(axis=0))
    assert cal.bz.sum() < 0.95 * len(rows) * len(cols)  # not a rectangle
    r = config.pucks.radius
    xs, ys = np.arange(cal.camera_x + 8, cal.camera_x + 20, 0.1), np.arange(-8.0, 8.0, 0.1)
    grid = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 1, 2)
    got = _inside(cal, grid, r, reference_box(config.controller.colour_back_up))
    ang = np.linspace(0, 2 * np.pi, RIM_POINTS, endpoint=False)
    rim = grid[:, 0, None, :] - (cal.camera_x, 0.0) + r * np.stack(
        [np.cos(ang), np.sin(ang)], axis=-1)
    outline = Polygon(bz_floor_polygon())
    # matplotlib's sign of radius follows the outline's orientation: take both
    a, b = (outline.contains_points(rim.reshape(-1, 2), radius=d).reshape(rim.shape[:2])
            for d in (-0.1, 0.1))
    inner, outer = a & b, a | b
    sure = inner.all(axis=1) | ~outer.all(axis=1)  # not within 0.05 cm of the outline
    assert got.sum() > 100 and sure.mean() > 0.9
    assert np.array_equal(got[sure], inner.all(axis=1)[sure])
