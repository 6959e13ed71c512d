"""Hand-built percepts and configs for the behaviour tests (no camera needed)."""

from __future__ import annotations

from typing import Any

import numpy as np

from patchsort.config import Config
from patchsort.percept import Blob, Percept

TAU_MATCH = 0.2  # explicit thresholds: unit tests must not depend on the camera model


def config(**overrides: Any) -> Config:
    """The paper's config with explicit thresholds and any dotted overrides."""
    base = {"controller.colour_back_up.tau_match": TAU_MATCH}
    base.update(overrides)
    return Config.paper().with_overrides(base)


def percept(bz: tuple[float, ...] = (0.0, 0.0, 0.0), **fields: Any) -> Percept:
    return Percept(bz=np.asarray(bz, dtype=float), **fields)


def blob(colour: int = 0, area: float = 10.0, row: float = 60.0, col: float = 80.0,
         bearing: float = 0.0, **fields: Any) -> Blob:
    values: dict[str, Any] = {"pixels": 20, "distance": 30.0, "near_robot": False,
                              "touches_gripper": False}
    values.update(fields)
    return Blob(colour=colour, area=area, row=row, col=col, bearing=bearing, **values)
