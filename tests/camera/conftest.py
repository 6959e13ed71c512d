"""Scene builders shared by the camera tests: explicit world states, no physics."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pytest

from patchsort.camera.sensor import Sensor
from patchsort.config import Config
from patchsort.world.state import WorldState

COLOURS = ("red", "green", "pink")


def scene(pucks: Sequence[tuple[float, float, int]] = (),
          robots: Sequence[tuple[float, float, float]] = ((0.0, 0.0, 0.0),)) -> WorldState:
    """A world state: pucks (x, y, colour code), robots (x, y, heading in radians)."""
    p = np.array([[x, y] for x, y, _ in pucks], dtype=float).reshape(-1, 2)
    c = np.array([k for _, _, k in pucks], dtype=np.int64)
    r = np.array(robots, dtype=float).reshape(-1, 3)
    return WorldState(0, p, c, r[:, :2].copy(), r[:, 2].copy(), COLOURS)


def config(**camera: object) -> Config:
    data: dict[str, object] = {"camera": dict(camera)} if camera else {}
    return Config.from_dict(data)


@pytest.fixture(scope="session")
def sensor() -> Sensor:
    return Sensor(Config.paper())


@pytest.fixture(scope="session")
def front(sensor: Sensor) -> float:
    """x of the camera in the robot frame."""
    return sensor.calibration.camera_x
