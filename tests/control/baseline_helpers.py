"""Hand-built percepts for the code's state-machine controllers (bhd, probseek, cachecons).

Blobs are placed by their ground point in the camera frame (x ahead of the camera, y left),
as ``control.clusters`` reads them back, and sized by ``AREA`` per puck (the config fixes
``controller.clusters.area_of_one``, so no camera is needed). Local maps are empty grids
with optional wall cells.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from patchsort.config import Config
from patchsort.localmap import WALL, LocalMap, MapGrid
from patchsort.percept import Blob, Percept
from patchsort.world.bodies import RobotGeometry

AREA = 40.0
RED, GREEN, PINK = 0, 1, 2


def config(**overrides: Any) -> Config:
    base: dict[str, Any] = {"controller.clusters.area_of_one": AREA}
    base.update(overrides)
    return Config.paper().with_overrides(base)


CAM = RobotGeometry.from_config(config()).camera_x


def blob_at(x: float, y: float, colour: int = RED, pucks: int = 1, **fields: Any) -> Blob:
    """A blob of ``pucks`` pucks whose ground point is (x, y) in the camera frame."""
    values: dict[str, Any] = {"pixels": 20 * pucks, "row": 60.0, "col": 80.0,
                              "near_robot": False, "touches_gripper": False}
    values.update(fields)
    return Blob(colour=colour, area=AREA * pucks, bearing=math.atan2(y, x + CAM),
                distance=math.hypot(x, y), **values)


def empty_map(cfg: Config | None = None, walls: tuple[tuple[float, float], ...] = ()
              ) -> LocalMap:
    """A local map of the config's extent, empty but for WALL cells at camera-frame points."""
    v = (cfg or config()).controller.vfh
    grid = MapGrid.build(v.cell_size, v.map_forward, v.map_side, CAM)
    occ = np.zeros(grid.shape, dtype=np.uint8)
    for x, y in walls:
        i, j = grid.cell_of(np.array([x]), np.array([y]))
        occ[int(i[0]), int(j[0])] = WALL
    return LocalMap(occ, grid)


def percept(*blobs: Blob, carrying: int | None = None, local_map: LocalMap | None = None
            ) -> Percept:
    return Percept(bz=np.zeros(3), carrying=carrying, blobs=tuple(blobs),
                   local_map=empty_map() if local_map is None else local_map)
