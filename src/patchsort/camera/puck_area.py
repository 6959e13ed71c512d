"""The ground area of one puck's blob by range: how the camera-only controllers count pucks.

The authors' controllers count the pucks of a cluster one by one: their simulated pucks are
DotPucks (a coloured dot inside an unseen ring, src/arena/DotPuck.java), so touching pucks
stay separate blobs. Our pucks are plain discs, and touching pucks merge into one blob, so a
blob's puck count is estimated as its ground area over the area one lone puck's blob has at
that range. That area is not constant (the puck's side shows more with range, pixels grow
coarser), so it is measured here once per camera config: one puck is rendered and measured
as the sensor does (``render``, ``measure``) at ranges 8-40 cm from the camera and bearings
-60..60 degrees, and the areas are averaged per range.
"""

from __future__ import annotations

import numpy as np

from patchsort.camera import measure as ms
from patchsort.camera.calibration import Calibration
from patchsort.camera.render import render_labels
from patchsort.camera.render_tables import RenderTables

RANGES = np.arange(8.0, 41.0, 1.0)  # cm from the camera
BEARINGS = np.radians(np.arange(-60.0, 61.0, 15.0))

def single_puck_area(calib: Calibration, tables: RenderTables
                     ) -> tuple[np.ndarray, np.ndarray]:
    """(ranges, areas): the mean ground area (cm^2) of a lone puck's blob at each range of
    ``RANGES`` (8, 9, ..., 40 cm from the camera) of the camera of ``calib`` and its render
    ``tables`` (``camera_for(config).puck_areas`` keeps them)."""
    r, b = np.meshgrid(RANGES, BEARINGS, indexing="ij")
    # observers placed so that the puck at the origin lies at (range, bearing) of the camera
    px = calib.camera_x + r * np.cos(b)
    py = r * np.sin(b)
    poses = np.column_stack([-px.ravel(), -py.ravel(), np.zeros(px.size)])
    labels = render_labels(tables, poses, np.full(len(poses), -1),
                           np.zeros((1, 2)), np.zeros(1, dtype=np.int64), np.zeros((0, 3)))
    counts, blobs = ms.measure_labels(calib, labels)  # the blobs a Percept lists
    area = np.array([_largest(blobs, first, n) for first, n in
                     counts[:, [ms.C_FIRST_BLOB, ms.C_BLOBS]].tolist()]).reshape(r.shape)
    means = np.nanmean(np.where(area > 0, area, np.nan), axis=1)
    ok = np.isfinite(means)
    # a range where the own gripper hides every placement takes its neighbours' value
    return RANGES.copy(), np.interp(RANGES, RANGES[ok], means[ok])


def _largest(blobs: np.ndarray, first: int, n: int) -> float:
    """The largest ground area of one frame's blobs (rows ``first`` on), NaN without any."""
    return max(blobs[first:first + n, ms.B_AREA].tolist(), default=np.nan)
