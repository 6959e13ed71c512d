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
    assert c.camera.focal == 52 and c.camera.k1 == -0.042 and c.camera.fov_deg == 187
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
