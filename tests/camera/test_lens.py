"""Lens models: rows to floor distances (the default lens and the SPEC's table for its
lens), what the own hull and gripper hide, OCamCalib import and its round trip."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from patchsort.camera.calibration import Calibration, build_calibration
from patchsort.camera.lens import (
    KannalaBrandt,
    ocamcalib_from_kannala_brandt,
    read_ocamcalib,
    write_ocamcalib,
)
from patchsort.config import CameraConfig, Config, ConfigError
from patchsort.world.bodies import RobotGeometry

from .conftest import config

#: the SPEC's lens (SPEC 2), for which its row -> floor table was worked out
SPEC_LENS = {"focal": 52.0, "k1": -0.042, "mount_height": 6.2, "pitch_deg": 5.0,
             "principal_point": None}


def principal_row(cam: CameraConfig) -> float:
    """Row of the principal point at the config's resolution (None: the image centre)."""
    if cam.principal_point is None:
        return (cam.height - 1) / 2
    return (cam.principal_point[1] + 0.5) * cam.scale - 0.5


def floor_distance_by_hand(row: float, cam: CameraConfig) -> float:
    """Meridian pixel -> floor distance ahead of the camera, solving the lens cubic with
    numpy's root finder (independent of the library's Newton inverse)."""
    f, k1 = cam.focal * cam.scale, cam.k1
    r = row - principal_row(cam)
    roots = np.roots([f * k1, 0.0, f, -abs(r)])
    theta = min(x.real for x in roots if abs(x.imag) < 1e-9 and x.real > 0)
    below = math.radians(cam.pitch_deg) + math.copysign(theta, r)
    return cam.mount_height / math.tan(below)


def meridian_ahead(cal: Calibration, row: int) -> float:
    col = int(cal.meridian)  # 79: half a pixel off the meridian, so compare the two columns
    return float(np.mean([cal.ground[row, c, 0] for c in (col, col + 1)])) - cal.camera_x


# The default lens (the refit: f 56.6, k1 -0.049, 8.24 cm up, pitched 2.6 degrees, principal
# row 54.4). The distances are not the SPEC's table, which is for the SPEC's lens (below):
# they were worked out once by hand (floor_distance_by_hand, numpy's cubic roots) for these
# defaults and rounded, so a change of the lens defaults shows here. Rows 89-91 and 114-119
# of the meridian image the own gripper (see the test after this one).
@pytest.mark.parametrize("row, ahead", [(65, 34.7), (70, 24.7), (76, 18.0), (80, 15.0),
                                        (88, 10.8), (100, 6.8), (110, 4.4)])
def test_rows_hit_the_floor_where_the_default_lens_puts_them(row: int, ahead: float) -> None:
    cfg = Config.paper()
    cal = build_calibration(cfg)
    got = meridian_ahead(cal, row)
    assert got == pytest.approx(ahead, rel=0.01)
    assert got == pytest.approx(floor_distance_by_hand(row, cfg.camera), rel=2e-3)


@pytest.mark.parametrize("row, spec", [(65, 32), (70, 21), (76, 14), (80, 12), (90, 7.6),
                                       (100, 5)])
def test_rows_hit_the_floor_where_spec_says_for_the_spec_lens(row: int, spec: float) -> None:
    """SPEC 2's table, on the lens it was written for (given explicitly)."""
    cfg = config(**SPEC_LENS)
    cal = build_calibration(cfg)
    ahead = meridian_ahead(cal, row)
    assert ahead == pytest.approx(spec, rel=0.05)
    assert ahead == pytest.approx(floor_distance_by_hand(row, cfg.camera), rel=2e-3)


def test_spec_lens_last_row_sees_the_own_hull() -> None:
    """SPEC's row 119 -> 1.7 cm ahead of the camera lies behind the hull's front edge
    (``camera_setback`` 2.52 ahead of the camera): the own hull hides it."""
    cfg = config(**SPEC_LENS)
    assert floor_distance_by_hand(119, cfg.camera) < cfg.robots.camera_setback
    cal = build_calibration(cfg)
    assert not cal.has_ground[119, 79:81].any()


def test_meridian_rows_hidden_by_the_own_hull_and_gripper_by_hand() -> None:
    """On the meridian, by hand: a floor ray is hidden where it lands behind the hull's
    front edge, or where its path between the held-puck-top plane and the floor passes
    within ``gripper_radius`` of the pocket's centre, unless it crosses that top plane in
    the hole (within 2 r - R of the centre: every held puck covers it)."""
    cfg = Config.paper()
    cal = build_calibration(cfg)
    geom = RobotGeometry.from_config(cfg)
    cam, z = cfg.camera, cfg.pucks.height
    big_r, hole = geom.gripper_radius, 2 * cfg.pucks.radius - geom.gripper_radius
    hidden_rows = []
    for row in range(cam.height):
        try:
            ahead = floor_distance_by_hand(row, cam)
        except ValueError:
            continue
        if ahead <= 0:  # at or above the horizon
            continue
        x_floor = geom.camera_x + ahead
        x_top = geom.camera_x + ahead * (1 - z / cam.mount_height)
        gap = 0.0 if x_top <= geom.gripper_centre <= x_floor else min(
            abs(x_top - geom.gripper_centre), abs(x_floor - geom.gripper_centre))
        in_pocket = gap <= big_r
        in_hole = abs(x_top - geom.gripper_centre) <= hole
        hidden = x_floor < geom.front or (in_pocket and not in_hole)
        seen = cal.has_ground[row, 79:81]
        assert seen.all() == seen.any(), row  # the two columns beside the meridian agree
        assert bool(seen.all()) == (not hidden), row
        if hidden:
            hidden_rows.append(row)
    # at the defaults: the gripper's ring above and below the hole, then the hull's edge
    assert hidden_rows == [89, 90, 91, *range(114, 120)]


def test_ground_points_match_hand_calculation_off_the_meridian() -> None:
    cfg = Config.paper()
    cam = cfg.camera
    cal = build_calibration(cfg)
    lens = cal.lens
    assert isinstance(lens, KannalaBrandt)
    f, k1 = cam.focal * cam.scale, cam.k1
    row0 = principal_row(cam)
    col0 = ((cam.principal_point[0] + 0.5) * cam.scale - 0.5 if cam.principal_point
            else (cam.width - 1) / 2)
    # (110, 60) of the old test now images the own gripper's ring; (105, 120) lies beside the
    # gripper and (100, 80) sees the floor through the pocket's hole
    for row, col in [(70, 20), (90, 140), (105, 120), (62, 100), (100, 80)]:
        assert cal.has_ground[row, col]
        dx, dy = col - col0, row - row0
        r = math.hypot(dx, dy)
        roots = np.roots([f * k1, 0, f, -r])
        theta = min(x.real for x in roots if abs(x.imag) < 1e-9 and x.real > 0)
        c = np.array([math.sin(theta) * dx / r, math.sin(theta) * dy / r, math.cos(theta)])
        p = math.radians(cam.pitch_deg)
        ray = np.array([-math.sin(p) * c[1] + math.cos(p) * c[2], -c[0],
                        -math.cos(p) * c[1] - math.sin(p) * c[2]])
        t = cam.mount_height / -ray[2]
        assert cal.ground[row, col] == pytest.approx([cal.camera_x + t * ray[0], t * ray[1]],
                                                     abs=1e-6)


def test_ocamcalib_round_trip_gives_the_same_ground_table(tmp_path: Path) -> None:
    """A calib_results.txt written from the default lens gives the same ground table:
    every ground point of the imported model reprojects within 0.5 px in the default one."""
    base = build_calibration(Config.paper())
    assert isinstance(base.lens, KannalaBrandt)
    path = tmp_path / "calib_results.txt"
    write_ocamcalib(ocamcalib_from_kannala_brandt(base.lens), path)
    imported = build_calibration(config(model="ocamcalib", ocamcalib_file=str(path)))
    ok = imported.has_ground & base.has_ground
    assert ok.sum() > 0.95 * base.has_ground.sum()
    g = imported.ground[ok]
    row, col = base.project(np.column_stack([g, np.zeros(len(g))]))
    rows, cols = np.nonzero(ok)
    assert np.hypot(row - rows, col - cols).max() < 0.5


def test_ocamcalib_file_scales_to_other_resolutions(tmp_path: Path) -> None:
    base = build_calibration(Config.paper())
    assert isinstance(base.lens, KannalaBrandt)
    path = tmp_path / "calib_results.txt"
    write_ocamcalib(ocamcalib_from_kannala_brandt(base.lens), path)
    big = build_calibration(config(model="ocamcalib", ocamcalib_file=str(path), width=320,
                                   height=240))
    ref = build_calibration(config(width=320, height=240))
    ok = big.has_ground & ref.has_ground
    g = big.ground[ok]
    row, col = ref.project(np.column_stack([g, np.zeros(len(g))]))
    rows, cols = np.nonzero(ok)
    assert np.hypot(row - rows, col - cols).max() < 0.5


def test_reader_parses_a_toolbox_file(tmp_path: Path) -> None:
    text = """#polynomial coefficients for the DIRECT mapping function (ocam_model.ss in MATLAB). These are used by cam2world

5 -1.229734e+02 0.000000e+00 2.571135e-03 -3.545553e-06 1.263007e-08 

#polynomial coefficients for the inverse mapping function (ocam_model.invpol in MATLAB). These are used by world2cam

4 175.412323 106.184226 -6.180302 15.466591 

#center: "row" and "column", starting from 0 (C convention)

242.876089 322.393245

#affine parameters "c", "d", "e"

1.000327 0.000118 0.000185

#image size: "height" and "width"

480 640
"""  # noqa: W291, E501
    path = tmp_path / "calib_results.txt"
    path.write_text(text)
    lens = read_ocamcalib(path, math.radians(187))
    assert (lens.height, lens.width) == (480, 640)
    assert lens.row0 == pytest.approx(242.876089) and lens.c == pytest.approx(1.000327)
    ray = lens.rays(np.array([242.876089]), np.array([322.393245]))
    assert ray[0] == pytest.approx([0, 0, 1], abs=1e-9)  # the centre looks along the axis


@pytest.mark.parametrize("content, message", [
    ("not a calibration", "expected 5 data lines"),
    ("3 1 2\n2 1 2\n1 1\n1 0 0\n10 10\n", "leading count"),
    ("2 -50 0\n2 1 x\n1 1\n1 0 0\n10 10\n", "not a number"),
    ("2 -50 0\n2 1 2\n1 1\n1 0 0\n10.5 10\n", "positive integers"),
])
def test_malformed_files_are_one_line_errors(tmp_path: Path, content: str, message: str) -> None:
    path = tmp_path / "calib_results.txt"
    path.write_text(content)
    with pytest.raises(ConfigError, match=message) as err:
        read_ocamcalib(path, math.radians(187))
    assert "\n" not in str(err.value)


def test_fov_beyond_the_lens_is_an_error() -> None:
    with pytest.raises(ConfigError, match="camera.fov_deg"):
        build_calibration(config(fov_deg=340))
