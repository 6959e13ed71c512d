"""The camera's view of its own gripper (``camera.self_view``, docs/fidelity/selfview.md): a
held puck shows through the hole and nowhere the own body hides, never in BZ, and gives the
carried colour; the gripper rows start at the first row of the own gripper's image."""

from __future__ import annotations

import numpy as np
import pytest

from patchsort.camera.cache import camera_for
from patchsort.camera.calibration import _pocket
from patchsort.camera.occupancy import local_map_tables
from patchsort.camera.render import render_labels
from patchsort.camera.render_tables import build_render_tables
from patchsort.camera.segment import with_masks
from patchsort.camera.sensor import Sensor
from patchsort.config import Config
from patchsort.labels import PUCK0
from patchsort.world.bodies import RobotGeometry

from .conftest import scene

OPTIONS = ("code", "held_puck")


def _config(option: str) -> Config:
    return Config.paper().with_overrides({"camera.self_view": option})


def _held_x(config: Config, ahead: float = 0.0) -> float:
    """x of a held puck's centre at the pocket's back (``ahead`` cm further in)."""
    g = RobotGeometry.from_config(config)
    return g.gripper_centre - (g.gripper_radius - config.pucks.radius) + ahead


def _shown(config: Config, x: float, y: float = 0.0, colour: int = 1
           ) -> tuple[np.ndarray, Sensor]:
    """The pixels a held puck at (x, y) shows on the robot at the origin, and the sensor."""
    sensor = Sensor(config)
    sensor.sense(scene([(x, y, colour)]))
    return sensor.labels[0] == PUCK0 + colour, sensor


def _whole_image(config: Config, x: float, y: float = 0.0) -> np.ndarray:
    """The puck's whole image: rendered on a calibration that hides nothing of the robot
    (``with_masks`` with every pixel in the hole), so no part is lost to the own body."""
    cal = camera_for(config).calibration
    tables = build_render_tables(config, with_masks(cal, hole=cal.valid))
    labels = render_labels(tables, np.zeros((1, 3)), np.array([-1]), np.array([[x, y]]),
                           np.array([1]), np.zeros((0, 3)))
    return labels[0] == PUCK0 + 1


def test_the_default_is_the_code_s_self_view() -> None:
    assert Config.paper().camera.self_view == "code"


def test_held_puck_shows_whole_through_the_hole_and_nowhere_hidden() -> None:
    """self_view = held_puck: every pixel of a puck held at the pocket's back shows it,
    down to its bottom edge, and the hole is exactly those pixels."""
    cfg = _config("held_puck")
    cal = camera_for(cfg).calibration
    _, hole = _pocket(cfg, RobotGeometry.from_config(cfg), cal.ray)
    shown, _ = _shown(cfg, _held_x(cfg))
    image = _whole_image(cfg, _held_x(cfg))
    hidden = cal.valid & ~cal.visible
    assert image.sum() > 500
    assert not (image & hidden).any()  # the own body hides none of it
    assert np.array_equal(shown, image)
    assert np.array_equal(shown, hole & cal.valid)
    assert np.flatnonzero(image.any(axis=1))[-1] >= np.flatnonzero(cal.valid.any(axis=1))[-1] - 1
    # the local map skips the hole, as the code skips its gripperHole pixels
    tables = local_map_tables(cal, cfg)
    assert not np.isin(tables.pixel, np.flatnonzero(hole)).any()


def test_code_self_view_hides_the_held_puck_s_near_side() -> None:
    """self_view = code (today's): the pocket outside the disc every held puck covers is
    hidden, and with it the lower rows of a puck held at the back."""
    cfg = _config("code")
    cal = camera_for(cfg).calibration
    shown, _ = _shown(cfg, _held_x(cfg))
    image = _whole_image(cfg, _held_x(cfg))
    assert (image & cal.valid & ~cal.visible).any()
    assert (shown <= image).all() and shown.sum() < image.sum()
    assert np.flatnonzero(shown.any(axis=1))[-1] < np.flatnonzero(image.any(axis=1))[-1]


@pytest.mark.parametrize("option", OPTIONS)
@pytest.mark.parametrize(("ahead", "y"), [(0.0, 0.0), (0.45, 0.0), (0.2, 0.35), (0.2, -0.35)])
def test_a_held_puck_is_never_in_bz_and_gives_the_carried_colour(option: str, ahead: float,
                                                                  y: float) -> None:
    """At the pocket's back, its centre or off to a side, the held puck covers no BZ pixel,
    and the carried colour is read from the hole (the sample lies in it)."""
    cfg = _config(option)
    cal = camera_for(cfg).calibration
    _, hole = _pocket(cfg, RobotGeometry.from_config(cfg), cal.ray)
    assert RobotGeometry.from_config(cfg).holds(_held_x(cfg, ahead), y)
    shown, sensor = _shown(cfg, _held_x(cfg, ahead), y, colour=2)
    percept = sensor.percepts(sensor.labels)[0]
    assert not (shown & cal.bz).any() and not (hole & cal.bz).any()
    assert not percept.bz.any()
    assert percept.carrying == 2
    assert hole.ravel()[cal.gripper_centre].all()
    if option == "held_puck":
        assert np.array_equal(cal.gripper_centre, np.flatnonzero(hole & cal.visible))


@pytest.mark.parametrize("option", OPTIONS)
def test_no_puck_no_carried_colour(option: str) -> None:
    sensor = Sensor(_config(option))
    assert sensor.sense(scene())[0].carrying is None


@pytest.mark.parametrize("option", OPTIONS)
def test_gripper_rows_start_at_the_first_row_of_the_own_gripper_s_image(option: str) -> None:
    """As the code's gripperHeight: the rows from the first row holding own-gripper body
    (hidden pocket) or hole pixels down to the image's bottom. At the default camera that
    is 31 rows, within the real robots' 29-34 (gripperBody of robots 113-116: 33, 29, 31,
    34; docs/fidelity/camera.md)."""
    cfg = _config(option)
    cal = camera_for(cfg).calibration
    pocket, hole = _pocket(cfg, RobotGeometry.from_config(cfg), cal.ray)
    body = pocket & cal.valid & ~cal.visible
    first = int(np.flatnonzero((body | (hole & cal.valid)).any(axis=1))[0])
    expect = np.arange(cal.height) >= first
    assert np.array_equal(cal.gripper_rows, expect)
    assert 29 <= cal.gripper_rows.sum() <= 34


def test_the_two_self_views_differ_only_in_the_pocket() -> None:
    """Switching the option changes which pocket pixels show (and the carried-colour
    sample), nothing outside the pocket: the hull, BZ and the gripper rows stay."""
    code, held = (camera_for(_config(o)).calibration for o in OPTIONS)
    cfg = _config("code")
    pocket, _ = _pocket(cfg, RobotGeometry.from_config(cfg), code.ray)
    changed = code.visible != held.visible
    assert changed.any() and (changed <= pocket).all()
    assert (held.visible >= code.visible).all()  # held_puck hides less
    assert np.array_equal(code.has_ground | changed, held.has_ground)
    assert np.array_equal(code.gripper_rows, held.gripper_rows)
    assert np.array_equal(code.bz, held.bz)  # BZ is the same floor either way
    assert np.array_equal(code.bz & ~code.visible, held.bz & ~held.visible)
