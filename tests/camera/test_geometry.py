"""Where things appear in the image, against hand calculation; ground areas (SPEC 2)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from patchsort.camera.labels import PUCK0
from patchsort.config import Config
from patchsort.vision import Sensor

from .conftest import scene


def row_by_hand(ahead: float, z: float, f: float = 52.0, k1: float = -0.042,
                pitch_deg: float = 5.0, cam_h: float = 6.2, h: int = 120) -> float:
    """Image row of a point on the meridian, ``ahead`` cm in front of the camera at height z."""
    theta = math.atan2(cam_h - z, ahead) - math.radians(pitch_deg)
    return (h - 1) / 2 + math.copysign(f * (abs(theta) + k1 * abs(theta) ** 3), theta)


@pytest.mark.parametrize("ahead", [10.0, 20.0, 35.0])
def test_puck_straight_ahead_is_centred_at_the_predicted_rows(sensor: Sensor, front: float,
                                                              ahead: float) -> None:
    sensor.sense(scene([(front + ahead, 0.0, 0)]))
    rows, cols = np.nonzero(sensor.labels[0] == PUCK0)
    r = 3.15
    lowest = row_by_hand(ahead - r, 0.0)  # near rim on the floor
    highest = row_by_hand(ahead + r, 0.6)  # far rim of the top face
    assert abs(rows.max() - lowest) <= 1.0
    assert abs(rows.min() - highest) <= 1.0
    assert cols.mean() == pytest.approx(79.5, abs=0.5)  # centred on the meridian


def test_puck_ninety_degrees_left_is_at_the_left_edge(sensor: Sensor, front: float) -> None:
    sensor.sense(scene([(front, 20.0, 1)]))
    rows, cols = np.nonzero(sensor.labels[0] == PUCK0 + 1)
    # by hand: direction to the top-face centre in the camera frame, then r = f(t + k1 t^3)
    p = math.radians(5)
    d = np.array([0.0, 20.0, 0.6 - 6.2])
    xc = -d[1]
    yc = -math.sin(p) * d[0] - math.cos(p) * d[2]
    zc = math.cos(p) * d[0] - math.sin(p) * d[2]
    t = math.atan2(math.hypot(xc, yc), zc)
    r = 52 * (t + -0.042 * t ** 3)
    col = 79.5 + r * xc / math.hypot(xc, yc)
    row = 59.5 + r * yc / math.hypot(xc, yc)
    assert math.degrees(t) == pytest.approx(90, abs=3)
    assert cols.min() - 1 <= col <= cols.max() + 1 and rows.min() - 1 <= row <= rows.max() + 1
    assert cols.min() < 0.1 * 160 and cols.max() < 0.15 * 160  # the circle edge is at 4


def test_the_horizon_is_where_the_pitch_puts_it(sensor: Sensor) -> None:
    cal = sensor.calibration
    # the optical axis is pitched 5 deg down: the horizon lies f*(5 deg) above the centre
    horizon = 59.5 - 52 * (math.radians(5) - 0.042 * math.radians(5) ** 3)
    rows = np.flatnonzero(cal.has_ground[:, 80])
    assert rows.min() == math.ceil(horizon)


def flat_puck_areas(ahead: float, height: float) -> tuple[float, int]:
    """Mean blob ground area and pixel count of one puck over sub-pixel placements."""
    sensor = Sensor(Config.from_dict({"pucks": {"height": height}}))
    cal = sensor.calibration
    # sample one image row's floor depth at this distance in 8 steps
    col = cal.ground[:, 80, 0] - cal.camera_x
    row = int(np.nanargmin(np.abs(col - ahead)))
    depth = abs(col[row] - col[row + 1])
    areas, pixels = [], []
    for k in range(8):
        x = cal.camera_x + ahead + depth * (k / 8 - 0.5)
        blob = sensor.sense(scene([(x, 0.3 * k / 8, 0)]))[0].blobs[0]
        areas.append(blob.area)
        pixels.append(blob.pixels)
    return float(np.mean(areas)), int(np.mean(pixels))


FOOTPRINT = math.pi * 3.15 ** 2  # 31.2 cm^2


def test_ground_area_of_a_flat_puck_is_its_footprint_at_every_distance() -> None:
    """Within 15 % from 8 to 40 cm (averaged over sub-pixel placements: at 40 cm one puck
    covers about 10 pixels, and a single placement can alias by a third), while its pixel
    count falls by more than 10x: the point of ground areas."""
    counts = {}
    for ahead in range(8, 41, 4):
        area, pixels = flat_puck_areas(float(ahead), 0.001)
        assert area == pytest.approx(FOOTPRINT, rel=0.15), ahead
        counts[ahead] = pixels
    assert counts[8] > 10 * counts[40]


def test_ground_plane_overestimates_a_real_puck_more_with_distance() -> None:
    """The 0.6 cm top face is imaged where the floor lies farther away: 1x-3x (about 1.3x
    at 8 cm, 2.5x at 40 cm)."""
    ratios = [flat_puck_areas(float(a), 0.6)[0] / FOOTPRINT for a in (8, 16, 24, 32, 40)]
    assert all(1.0 < r < 3.0 for r in ratios)
    assert ratios[0] < 1.5 and ratios[-1] > ratios[0]
