"""Config: paper defaults, TOML round trip, overrides and one-line validation errors."""

from __future__ import annotations

import math

import pytest

from patchsort.config import Config, ConfigError


def test_paper_defaults_follow_spec() -> None:
    c = Config.paper()
    assert (c.table.length, c.table.width) == (177.0, 111.0)
    assert c.table.end_radius == 55.5 and c.table.end_centre == 33.0
    assert c.pucks.diameter == 6.3 and c.pucks.count == 30
    assert c.pucks.colours == ["red", "green", "pink"]
    assert (c.robots.length, c.robots.width) == (12.5, 10.8)
    assert math.isclose(c.physics.dt, 1 / 14) and c.physics.substeps == 3
    assert c.physics.linear_damping == 10 and c.physics.angular_damping == 10
    # SPEC 1: the code's gripper pocket and camera relation; JBox2D 2.1.2 damping; no sleep
    assert (c.robots.gripper_radius, c.robots.gripper_mouth_deg) == (3.6, 65.0)
    assert (c.robots.gripper_offset, c.robots.camera_setback) == (6.12, 2.52)
    assert c.physics.damping_law == "jbox2d_2_1" and c.physics.sleep_time == 0.0
    # SPEC 2's 187 degree field; the lens and mount are our refit with the camera as the
    # robot's origin (docs/fidelity/camera.md), not SPEC 2's table (f 52, k1 -0.042, 6.2 cm,
    # 5 degrees, image centre), which predates it
    assert c.camera.fov_deg == 187
    assert (c.camera.focal, c.camera.k1) == (56.6, -0.049)
    assert (c.camera.mount_height, c.camera.pitch_deg) == (8.24, 2.6)
    assert c.camera.principal_point == (79.5, 54.4)
    assert c.controller.colour_back_up.turn_forward == 0.0  # the code's pure spins
    assert c.controller.steer_away.big_turn_forward == 0.0
    assert c.controller.escape.k == 0.1 and c.controller.escape.duration == 60
    assert c.controller.steer_away.big_turn_probability == 0.05
    assert c.experiment.steps == 60000 and c.metrics.log_every == 100


def test_toml_round_trip_is_exact() -> None:
    c = Config.paper().with_overrides({"robots.count": 5, "experiment.seed": 11,
                                       "layout.pucks": [[1.0, 2.0, "red"]]})
    again = Config.from_toml(c.to_toml())
    assert again == c
    assert again.to_toml() == c.to_toml()


@pytest.mark.parametrize("overrides, field", [
    ({"robots.count": -1}, "robots.count"),
    ({"camera.fov_deg": 400}, "camera.fov_deg"),
    ({"metrics.rule": "hexagon"}, "metrics.rule"),
    ({"layout.pucks": [[0.0, 0.0, "blue"]]}, "layout.pucks"),
])
def test_bad_values_name_the_field(overrides: dict, field: str) -> None:
    with pytest.raises(ConfigError) as err:
        Config.paper().with_overrides(overrides)
    assert field in str(err.value)
    assert "\n" not in str(err.value)


def test_unknown_fields_are_refused() -> None:
    with pytest.raises(ConfigError, match="robots.colour: no such config field"):
        Config.paper().with_overrides({"robots.colour": 1})
    with pytest.raises(ConfigError, match="unknown field"):
        Config.from_toml("[robots]\nspeed = 3\n")


def test_malformed_toml_is_one_line() -> None:
    with pytest.raises(ConfigError) as err:
        Config.from_toml("[robots\n", source="bad.toml")
    assert str(err.value).startswith("bad.toml: not valid TOML")


def test_layout_robot_count_must_match() -> None:
    with pytest.raises(ConfigError, match="layout.robots gives 1 poses but robots.count is 3"):
        Config.paper().with_overrides({"layout.robots": [[0.0, 0.0, 0.0]]})
