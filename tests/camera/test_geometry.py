"""Where things appear in the image, against hand calculation; ground areas (SPEC 2)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from patchsort.camera.sensor import Sensor
from patchsort.config import CameraConfig, Config
from patchsort.labels import PUCK0
from patchsort.world.bodies import RobotGeometry

from .conftest import scene

CAM = Config.paper().camera  # the lens and mount the hand calculations below use


def centre(cam: CameraConfig = CAM) -> tuple[float, float]:
    """(row, col) of the principal point at the config's resolution (None: image centre)."""
    if cam.principal_point is None:
        return (cam.height - 1) / 2, (cam.width - 1) / 2
    col, row = cam.principal_point
    return (row + 0.5) * cam.scale - 0.5, (col + 0.5) * cam.scale - 0.5


def row_by_hand(ahead: float, z: float, cam: CameraConfig = CAM) -> float:
    """Image row of a point on the meridian, ``ahead`` cm in front of the camera at height z."""
    f, k1 = cam.focal * cam.scale, cam.k1
    theta = math.atan2(cam.mount_height - z, ahead) - math.radians(cam.pitch_deg)
    return centre(cam)[0] + math.copysign(f * (abs(theta) + k1 * abs(theta) ** 3), theta)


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
    assert cols.mean() == pytest.approx(centre()[1], abs=0.5)  # centred on the meridian


def test_puck_far_to_the_left_is_at_the_left_edge(sensor: Sensor, front: float) -> None:
    """A puck just clear of the hull's front edge, 30 cm to the left: almost 80 degrees off
    the axis, near the image's left edge. (A puck abeam the camera, 90 degrees, is hidden:
    the camera sits ``camera_setback`` behind the hull's front edge, and the own hull hides
    the floor behind that edge.)"""
    cfg = Config.paper()
    x = RobotGeometry.from_config(cfg).front + cfg.pucks.radius + 0.05
    sensor.sense(scene([(x, 30.0, 1)]))
    rows, cols = np.nonzero(sensor.labels[0] == PUCK0 + 1)
    # by hand: direction to the top-face centre in the camera frame, then r = f(t + k1 t^3)
    p = math.radians(CAM.pitch_deg)
    d = np.array([x - front, 30.0, 0.6 - CAM.mount_height])
    xc = -d[1]
    yc = -math.sin(p) * d[0] - math.cos(p) * d[2]
    zc = math.cos(p) * d[0] - math.sin(p) * d[2]
    t = math.atan2(math.hypot(xc, yc), zc)
    r = CAM.focal * CAM.scale * (t + CAM.k1 * t ** 3)
    row0, col0 = centre()
    col = col0 + r * xc / math.hypot(xc, yc)
    row = row0 + r * yc / math.hypot(xc, yc)
    assert math.degrees(t) > 75
    assert cols.min() - 1 <= col <= cols.max() + 1 and rows.min() - 1 <= row <= rows.max() + 1
    assert cols.min() < 0.1 * 160 and cols.max() < 0.15 * 160  # the circle edge is at -1


def test_the_horizon_is_where_the_pitch_puts_it(sensor: Sensor) -> None:
    cal = sensor.calibration
    # the optical axis is pitched down: the horizon lies f*(p + k1 p^3) above the centre
    p = math.radians(CAM.pitch_deg)
    horizon = centre()[0] - CAM.focal * CAM.scale * (p + CAM.k1 * p ** 3)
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


def nearest_clear_of_the_gripper() -> int:
    """The first whole distance ahead of the camera at which a puck's near rim lies beyond
    the gripper pocket's front (13 cm at the defaults): nearer, the own gripper hides part of
    it (the pocket's image is masked but for its hole), so its blob is not its footprint."""
    cfg = Config.paper()
    g = RobotGeometry.from_config(cfg)
    return math.ceil(g.gripper_centre + g.gripper_radius - g.camera_x + cfg.pucks.radius)


def test_ground_area_of_a_flat_puck_is_its_footprint_at_every_distance() -> None:
    """Within 15 % from the gripper's front to 40 cm (averaged over sub-pixel placements: at
    40 cm one puck covers about 10 pixels, and a single placement can alias by a third),
    while its pixel count falls by more than 10x: the point of ground areas."""
    near = nearest_clear_of_the_gripper()
    assert near <= 14  # the near end the test was meant for: within a puck or two
    counts = {}
    for ahead in [near, *range(16, 41, 4)]:
        area, pixels = flat_puck_areas(float(ahead), 0.001)
        assert area == pytest.approx(FOOTPRINT, rel=0.15), ahead
        counts[ahead] = pixels
    assert counts[near] > 10 * counts[40]


def test_ground_plane_overestimates_a_real_puck_more_with_distance() -> None:
    """The 0.6 cm top face is imaged where the floor lies farther away: 1x-3x (about 1.2x
    at 13 cm, 1.8x at 40 cm on the default camera, 8.24 cm up)."""
    near = nearest_clear_of_the_gripper()
    ratios = [flat_puck_areas(float(a), 0.6)[0] / FOOTPRINT for a in (near, 16, 24, 32, 40)]
    assert all(1.0 < r < 3.0 for r in ratios)
    assert ratios[0] < 1.5 and ratios[-1] > ratios[0]
