"""Lens models: the SPEC's row-to-floor table, OCamCalib import and its round trip."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from patchsort.camera.calibration import build_calibration
from patchsort.camera.lens import (
    KannalaBrandt,
    ocamcalib_from_kannala_brandt,
    read_ocamcalib,
    write_ocamcalib,
)
from patchsort.config import Config, ConfigError

from .conftest import config


def floor_distance_by_hand(row: float, h: int = 120, f: float = 52.0, k1: float = -0.042,
                           pitch_deg: float = 5.0, cam_h: float = 6.2) -> float:
    """Meridian pixel -> floor distance ahead of the camera, solving the lens cubic with
    numpy's root finder (independent of the library's Newton inverse)."""
    r = row - (h - 1) / 2
    roots = np.roots([f * k1, 0.0, f, -abs(r)])
    theta = min(x.real for x in roots if abs(x.imag) < 1e-9 and x.real > 0)
    below = math.radians(pitch_deg) + math.copysign(theta, r)
    return cam_h / math.tan(below)


@pytest.mark.parametrize("row, spec", [(65, 32), (70, 21), (76, 14), (80, 12), (90, 7.6),
                                       (100, 5), (119, 1.7)])
def test_rows_hit_the_floor_where_spec_says(row: int, spec: float) -> None:
    cal = build_calibration(Config.paper())
    col = int(cal.meridian)  # 79: half a pixel off the meridian, so compare the two columns
    ahead = np.mean([cal.ground[row, c, 0] for c in (col, col + 1)]) - cal.camera_x
    assert ahead == pytest.approx(spec, rel=0.05)
    assert ahead == pytest.approx(floor_distance_by_hand(row), rel=2e-3)


def test_ground_points_match_hand_calculation_off_the_meridian() -> None:
    cal = build_calibration(Config.paper())
    lens = cal.lens
    assert isinstance(lens, KannalaBrandt)
    for row, col in [(70, 20), (90, 140), (110, 60), (62, 100)]:
        dx, dy = col - 79.5, row - 59.5
        r = math.hypot(dx, dy)
        roots = np.roots([52 * -0.042, 0, 52, -r])
        theta = min(x.real for x in roots if abs(x.imag) < 1e-9 and x.real > 0)
        cam = np.array([math.sin(theta) * dx / r, math.sin(theta) * dy / r, math.cos(theta)])
        p = math.radians(5)
        ray = np.array([-math.sin(p) * cam[1] + math.cos(p) * cam[2], -cam[0],
                        -math.cos(p) * cam[1] - math.sin(p) * cam[2]])
        t = 6.2 / -ray[2]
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
