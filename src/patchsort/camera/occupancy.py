"""Label images -> local maps: the compiled kernel beside the sensor's (LocalMap.java's
``extractOccupancy``).

Each calibrated pixel's ground point falls in one cell of the map; ``LocalMapTables`` lists
the pixels whose ground point lies inside the map's window, in the code's scan order
(image column by column, each column top to bottom), with their cells. The code's loop
writes every pixel's label into its cell, so a cell keeps the label of its *last* pixel
that writes at all; the kernel finds the same cell by cell instead: it reads each cell's
pixels from the last back to the first one that writes (nearly always the last), so a
frame costs one read per mapped cell rather than one write per mapped pixel. Which pixels
take part is the code's rule in our terms:

- pixels without a ground point are uncalibrated (masked, own hull, above the horizon);
- the own gripper's pocket (the *hole* the carried colour is read through) is skipped
  (``!pixelCalib.gripperHole``), so a held puck is no obstacle;
- a MASKED label (the code's HIDDEN) writes nothing: "we don't see HIDDEN things".

A wall or robot pixel's ground point is where its ray meets the floor, at or beyond the
obstacle's base (the code's grid camera samples the world at exactly these points), so the
obstacle cells nearest the robot sit at the base of what it sees.
``tests/camera/test_occupancy.py`` holds the plain numpy oracle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np

from patchsort.camera.calibration import Calibration, _pocket
from patchsort.config import Config
from patchsort.labels import FLOOR, PUCK0, ROBOT, WALL
from patchsort.localmap import NOTHING, LocalMap, MapGrid
from patchsort.world.bodies import RobotGeometry


@dataclass(frozen=True, eq=False)
class LocalMapTables:
    """What the kernel needs of one camera config.

    Attributes:
        grid: the map's cells.
        pixel: (P,) flat pixel indices (row * W + col) in the code's scan order.
        cell: (P,) flat cell index (i * n_forward + j) of each listed pixel.
        code: (256,) int16 cell code of each label, -1 for labels that write nothing.
        cell_start: (cells + 1,) cell c's pixels are ``cell_pixels[cell_start[c]:
            cell_start[c + 1]]``, in scan order.
        cell_pixels: (P,) the listed pixels grouped by cell.
    """

    grid: MapGrid
    pixel: np.ndarray
    cell: np.ndarray
    code: np.ndarray
    cell_start: np.ndarray
    cell_pixels: np.ndarray


def local_map_tables(calibration: Calibration, config: Config) -> LocalMapTables:
    """The pixel and cell tables of ``config``'s camera and ``controller.vfh`` window."""
    cal, v = calibration, config.controller.vfh
    grid = MapGrid.build(v.cell_size, v.map_forward, v.map_side, cal.camera_x)
    _, hole = _pocket(config, RobotGeometry.from_config(config), cal.ray)
    x = cal.ground[..., 0] - cal.camera_x
    y = cal.ground[..., 1]
    with np.errstate(invalid="ignore"):
        inside = (cal.has_ground & ~hole & (x >= 0) & (x <= v.map_forward)
                  & (np.abs(y) <= v.map_side))
    cols, rows = np.nonzero(inside.T)  # column by column, each top to bottom
    i, j = grid.cell_of(x[rows, cols], y[rows, cols])
    pixel = (rows * cal.width + cols).astype(np.int64)
    cell = (i * grid.n_forward + j).astype(np.int64)
    by_cell = np.argsort(cell, kind="stable")  # grouped by cell, scan order within
    start = np.searchsorted(cell[by_cell], np.arange(grid.n_side * grid.n_forward + 1))
    return LocalMapTables(grid=grid, pixel=pixel, cell=cell,
                          code=label_codes(len(cal.colours)),
                          cell_start=start.astype(np.int64),
                          cell_pixels=np.ascontiguousarray(pixel[by_cell]))


def label_codes(n_colours: int) -> np.ndarray:
    """(256,) the cell code each label writes: the label itself (cells hold label codes;
    FLOOR writes NOTHING, the same code), -1 for labels that write nothing: MASKED and
    codes of no puck colour."""
    code = np.full(256, -1, dtype=np.int16)
    written = np.array([FLOOR, WALL, ROBOT, *range(PUCK0, PUCK0 + n_colours)])
    code[written] = written
    return code


@nb.njit(cache=True, nogil=True)
def fill_occupancy(labels: np.ndarray, cell_start: np.ndarray, cell_pixels: np.ndarray,
                   code: np.ndarray, out: np.ndarray) -> None:
    """Write the occupancy grids ``out`` (M, cells) of flat label images ``labels``
    (M, H*W): each cell takes the code of its last pixel that writes, else NOTHING."""
    for m in range(labels.shape[0]):
        grid = out[m]
        frame = labels[m]
        for c in range(grid.shape[0]):
            v = NOTHING
            for q in range(cell_start[c + 1] - 1, cell_start[c] - 1, -1):
                k = code[frame[cell_pixels[q]]]
                if k >= 0:
                    v = k
                    break
            grid[c] = v


def build_local_maps(labels: np.ndarray, tables: LocalMapTables) -> list[LocalMap]:
    """The local map of each label image (M, H, W) of this camera."""
    m = labels.shape[0]
    flat = np.ascontiguousarray(labels, dtype=np.uint8).reshape(m, -1)
    g = tables.grid
    out = np.empty((m, g.n_side * g.n_forward), dtype=np.uint8)
    fill_occupancy(flat, tables.cell_start, tables.cell_pixels, tables.code, out)
    grids = out.reshape(m, g.n_side, g.n_forward)
    grids.flags.writeable = False  # maps are read-only data, like a Percept
    return [LocalMap(grids[k], g) for k in range(m)]


def build_local_map(labels: np.ndarray, tables: LocalMapTables) -> LocalMap:
    """The local map of one robot's label image (H, W)."""
    return build_local_maps(labels[None], tables)[0]
