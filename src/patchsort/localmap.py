"""A robot's local map: what its camera sees this step, as an occupancy grid on the floor.

The authors' later code (PuckSwarm, src/localmap/LocalMap.java) steers its BHD, ProbSeek and
Cache Consensus controllers with VFH+ over such a map. Every calibrated camera pixel has a
ground point; the pixel's label is written into the grid cell of that point, pixel after
pixel, so a cell holds the label of the last pixel that falls in it (``extractOccupancy``),
the code's column-by-column order. Walls and robots are obstacles; pucks are obstacles too
unless a controller ignores them (VFH+'s ``ignorePucks``).

Frame: the camera's (the code's ``GridCalibration`` puts the robot frame at the camera),
x forward, y left, cm. ``MapGrid.camera_x`` is where the camera sits in our robot frame
(ahead of the hull centre). Cell ``(i, j)`` lies at ``x = j * cell``,
``y = side - i * cell`` (``getGroundPlane``); a point falls in the cell of
``i = int(0.5 + (side - y) / cell)``, ``j = int(0.5 + x / cell)`` (``getGridPoint``).

This module is data only (numpy, no camera import): the camera's sensor builds the maps
(``patchsort.camera.occupancy``), controllers read them (``patchsort.control.vfh``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from patchsort.labels import FLOOR, PUCK0, ROBOT, WALL
from patchsort.labels import puck_label as puck_code

__all__ = ["NOTHING", "PUCK0", "ROBOT", "WALL", "LocalMap", "MapGrid", "puck_code"]

#: Cell codes are the label codes (``patchsort.labels``): a cell holds the label of the
#: pixel that wrote it (the code's ``SensedType``: WALL, ROBOT, ``PUCK0 + k`` for puck
#: colour k). ``NOTHING`` is a cell no wall, robot or puck pixel wrote: floor seen there,
#: or nothing seen at all; ``MASKED`` (the code's HIDDEN) is never written.
NOTHING = FLOOR


@dataclass(frozen=True, eq=False)
class MapGrid:
    """The cells of the local map (one per camera config).

    Attributes:
        cell: cell size, cm (``LocalMap.CELL_SIZE``).
        side: y of the leftmost cells (the code's ``maxYr``), cm.
        n_side, n_forward: cells across (i, left to right) and ahead (j, from the camera).
        camera_x: the camera's x in the robot frame (hull centre at 0), cm.
        x, y: (n_side, n_forward) each cell's ground point in the camera frame, cm.
    """

    cell: float
    side: float
    n_side: int
    n_forward: int
    camera_x: float
    x: np.ndarray
    y: np.ndarray

    @classmethod
    def build(cls, cell: float, forward: float, side: float, camera_x: float = 0.0) -> MapGrid:
        """The grid covering ``0 <= x <= forward`` and ``|y| <= side`` (cm), sized as the code
        sizes its grid by the calibrated points' extent (``LocalMap(Calibration)``)."""
        n_side = int(0.5 + 2.0 * side / cell) + 1
        n_forward = int(0.5 + forward / cell) + 1
        i, j = np.mgrid[0:n_side, 0:n_forward].astype(float)
        return cls(cell=cell, side=side, n_side=n_side, n_forward=n_forward,
                   camera_x=camera_x, x=cell * j, y=side - cell * i)

    @property
    def shape(self) -> tuple[int, int]:
        return (self.n_side, self.n_forward)

    def cell_of(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Cell indices (i, j) of camera-frame points inside the grid (``getGridPoint``)."""
        i = (0.5 + (self.side - np.asarray(y, float)) / self.cell).astype(np.int64)
        j = (0.5 + np.asarray(x, float) / self.cell).astype(np.int64)
        return i, j


@dataclass(frozen=True, eq=False)
class LocalMap:
    """One robot's occupancy grid of one camera frame.

    Attributes:
        occupancy: (n_side, n_forward) uint8 cell codes (``NOTHING``, ``WALL``, ``ROBOT``,
            ``PUCK0 + k``), indexed ``[i, j]`` as the code's ``occupancy.pixels[i][j]``.
        grid: the cells' geometry.
    """

    occupancy: np.ndarray
    grid: MapGrid

    def occupied(self, ignore_pucks: bool = False) -> np.ndarray:
        """(n_side, n_forward) cells VFH+ treats as obstacles (all but NOTHING, and but
        pucks when ``ignore_pucks``)."""
        occ = self.occupancy
        return (occ == WALL) | (occ == ROBOT) if ignore_pucks else occ != NOTHING

    def obstacles(self, ignore_pucks: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """(x, y) of the obstacle cells, camera frame, cm (in the code's cell order)."""
        mask = self.occupied(ignore_pucks)
        return self.grid.x[mask], self.grid.y[mask]

    def freer_side(self) -> int:
        """1 if the left half of the grid holds no more WALL and ROBOT cells than the right
        half, else -1 (``LocalMap.getFreeerSide``; pucks do not count; the middle column
        of an odd grid counts as right, as the code's ``width / 2``)."""
        hard = (self.occupancy == WALL) | (self.occupancy == ROBOT)
        half = self.grid.n_side // 2
        return 1 if int(hard[:half].sum()) <= int(hard[half:].sum()) else -1

    def without(self, code: int) -> LocalMap:
        """This map with cells of ``code`` cleared (``postFilterOccupancy``: Cache Consensus
        clears the carried colour so the robot does not avoid its own cache)."""
        occ = self.occupancy.copy()
        occ[occ == code] = NOTHING
        return LocalMap(occ, self.grid)

    def closest_robot(self) -> tuple[float, float] | None:
        """(x, y) of the nearest ROBOT cell, or None (``getClosestRobotVec2``)."""
        mask = self.occupancy == ROBOT
        if not mask.any():
            return None
        x, y = self.grid.x[mask], self.grid.y[mask]
        k = int(np.argmin(np.hypot(x, y)))
        return float(x[k]), float(y[k])
