"""The robots' eyes: world snapshot -> label images -> one ``Percept`` per robot (SPEC 2, 3).

``Sensor.sense`` renders every robot's camera in one compiled call, measures every frame in
another, and wraps the numbers in small ``Percept`` objects, the only thing the behaviours
see. What each field means is the paper's (section II):

- ``bz``: p_i, the proportion of backup-zone pixels of each puck colour (colour-back-up);
- ``wall_*`` / ``robot_*``: WALL pixels in the wall zone and ROBOT pixels in the robot zone,
  per image half (steer-away);
- ``robot_fraction``: p_r, ROBOT pixels over active (unmasked) pixels (escape);
- ``carrying``: the colour shown by more than half of the gripper-centre pixels;
- ``blobs``: 8-connected components per colour with their ground areas (colour-seek);
  a laden robot's above its gripper rows only (the code's crop);
- ``local_map``: the obstacle grid VFH+ steers by (``patchsort.localmap``), only for a
  ``Sensor(config, local_map=True)``, which the simulation makes when a controller asks.

>>> from patchsort import Config, Simulation
>>> sim = Simulation(Config.paper(), seed=7)
>>> len(Sensor(sim.config).sense(sim.state()))
3
"""

from __future__ import annotations

import math
from typing import Any, TypeVar

import numpy as np

from patchsort.camera import measure as ms
from patchsort.camera.cache import Camera, camera_for
from patchsort.camera.calibration import Calibration
from patchsort.camera.occupancy import LocalMapTables, build_local_maps
from patchsort.camera.render import puck_labels, render_frames, static_args
from patchsort.camera.render_tables import RenderTables
from patchsort.config import Config
from patchsort.localmap import LocalMap
from patchsort.percept import Blob, Percept
from patchsort.world.state import WorldState

T = TypeVar("T")


class Sensor:
    """All robots' cameras and vision for one config (its ``Camera``, the calibration and
    tables, is shared and cached: ``camera.cache``).

    Args:
        config: the trial's configuration.
        local_map: also give each percept its ``local_map`` (for controllers that steer
            with VFH+; off for the paper's, which never read one).
        calibration: per-pixel tables to measure label images with instead of the
            camera's (a real robot's masks on our lens: ``segment.with_masks``); such a
            sensor only measures label images (``percepts``) and must not ``render``.

    Attributes:
        camera: the config's camera (``camera_for(config)``).
        calibration: the camera's per-pixel geometry.
        tables: the renderer's static tables of that camera.
        labels: the last rendered label images, (N, H, W) uint8.
        map_tables: the local-map kernel's tables, or None when maps are not built.
    """

    def __init__(self, config: Config, local_map: bool = False,
                 calibration: Calibration | None = None) -> None:
        self.config = config
        self.camera: Camera = camera_for(config)
        self.calibration: Calibration = (self.camera.calibration if calibration is None
                                         else calibration)
        self.tables: RenderTables = self.camera.render_tables
        self.map_tables: LocalMapTables | None = self.camera.map_tables if local_map else None
        self.n_colours = len(config.pucks.colours)
        self._blobs = np.zeros((0, ms.N_BLOB))
        self._allocate(0)
        self._last = self.labels  # the frames of the last render (``labels`` or a subset)
        self._static: tuple[Any, ...] = static_args(self.tables)
        self._colour_of: np.ndarray | None = None  # the read-only colours _puck_lab is of
        self._puck_lab = np.zeros(0, dtype=np.uint8)

    def _new_counts(self, n: int) -> np.ndarray:
        return np.zeros((n, ms.N_FIXED + 2 * self.n_colours), dtype=np.int64)

    def render(self, state: WorldState, which: list[int] | None = None) -> np.ndarray:
        """Every robot's label image of ``state`` (N, H, W), also kept as ``labels``.

        ``which``: render only these robots' frames (in ``labels``, the others keep the
        frame they last rendered); ``perceive`` then measures just these, in this order.

        The kernel is called directly with arrays kept from step to step (the static
        tables, the poses, the flat frames, the pucks' labels while the state's colours
        are the same read-only array, as a trial's snapshots share it): ``render_labels``
        would convert and check them all again, every step.
        """
        n = state.n_robots
        if self.labels.shape[0] != n:
            self._allocate(n)
        pose = self._pose  # (x, y, heading) per robot, filled in place: no new array a step
        pose[:, :2] = state.robot_xy
        pose[:, 2] = state.robot_heading
        if which is None or len(which) == n and list(which) == self._all:
            self._last = self.labels
            obs, obs_self, flat = pose, self._arange, self._flat_labels
        else:
            m = len(which)
            self._last = self._frames[:m]
            obs_self = np.asarray(which, dtype=np.int64)
            obs, flat = pose[obs_self], self._flat_frames[:m]
        m = len(obs)
        colour = state.puck_colour
        if colour is not self._colour_of:
            self._puck_lab = puck_labels(colour)
            self._colour_of = None if colour.flags.writeable else colour
        # (mypy counts the starred static tables as too many arguments)
        render_frames(flat, obs, obs_self,  # type: ignore[call-arg]
                      np.ascontiguousarray(state.puck_xy, dtype=float).reshape(-1, 2),
                      self._puck_lab, pose, *self._static, False, self._counts[:m],
                      self._spans[:m], self._depth[:m])
        if self._last is not self.labels:
            self.labels[obs_self] = self._last
        return self.labels

    def _allocate(self, n: int) -> None:
        """The frames and scratch arrays of ``n`` robots."""
        cal = self.calibration
        self.labels = np.zeros((n, *cal.shape), dtype=np.uint8)
        self._frames = np.empty((n, *cal.shape), dtype=np.uint8)
        self._flat_labels = self.labels.reshape(n, cal.height * cal.width)
        self._flat_frames = self._frames.reshape(n, cal.height * cal.width)
        self._counts = self._new_counts(n)
        self._spans = np.empty((n, cal.height, 4), dtype=np.int32)
        self._depth = np.empty((n, cal.height * cal.width))
        self._pose = np.empty((n, 3))
        self._arange = np.arange(n, dtype=np.int64)
        self._all = list(range(n))

    def sense(self, state: WorldState, which: list[int] | None = None) -> list[Percept]:
        """Render robots' views of ``state`` (all, or ``which``) and turn each into a
        ``Percept`` (in the order of ``which``)."""
        self.render(state, which)
        return self.perceive()

    def perceive(self) -> list[Percept]:
        """Percepts of the frames the last ``render`` made (reusing its counts and spans)."""
        m = len(self._last)
        return self._percepts(*self.measure(self._last,
                                            spans=(self._counts[:m], self._spans[:m])),
                              self._maps(self._last))

    def percepts(self, labels: np.ndarray) -> list[Percept]:
        """Percepts of any label images (N, H, W) of this camera."""
        return self._percepts(*self.measure(labels), self._maps(labels))

    def _maps(self, labels: np.ndarray) -> list[LocalMap] | None:
        """The frames' local maps when this sensor builds them, else None."""
        return None if self.map_tables is None else build_local_maps(labels, self.map_tables)

    def measure(self, labels: np.ndarray, ids: np.ndarray | None = None,
                spans: tuple[np.ndarray, np.ndarray] | None = None
                ) -> tuple[np.ndarray, np.ndarray]:
        """Raw count and blob tables of label images (see ``camera.measure``).

        ``spans``: the renderer's (counts, spans) of these very images (the counts are
        completed in place); without them a full scan finds them.
        """
        counts, self._blobs = ms.measure_labels(self.calibration, labels, spans, self._blobs,
                                                ids)
        return counts, self._blobs

    def _percepts(self, counts: np.ndarray, blobs: np.ndarray,
                  maps: list[LocalMap] | None = None) -> list[Percept]:
        """One ``Percept`` per row of the count table; the blob table's rows are the
        frames' blobs one after the other (converted to Python objects all at once);
        ``maps``: the frames' local maps, if built."""
        nc = self.n_colours
        cal = self.calibration
        n_grip = len(cal.gripper_centre)
        bz = counts[:, ms.N_FIXED:ms.N_FIXED + nc] / max(1, len(cal.bz_index))
        rows = counts.tolist()
        found = _blobs(blobs[:sum(row[ms.C_BLOBS] for row in rows)])
        out = []
        for m, row in enumerate(rows):
            grip = row[ms.N_FIXED + nc:ms.N_FIXED + 2 * nc]
            carrying = None
            if nc and n_grip:
                k = grip.index(max(grip))  # the first most frequent, as argmax
                if grip[k] * 2 > n_grip:  # the rule measure_frames crops laden frames by
                    carrying = k
            first, n, active = row[ms.C_FIRST_BLOB], row[ms.C_BLOBS], row[ms.C_ACTIVE]
            fields = {
                "bz": bz[m], "wall_left": row[ms.C_WALL_L], "wall_right": row[ms.C_WALL_R],
                "robot_left": row[ms.C_ROBOT_L], "robot_right": row[ms.C_ROBOT_R],
                "robot_fraction": row[ms.C_ROBOT] / active if active else 0.0,
                "carrying": carrying, "blobs": found[first:first + n]}
            if maps is not None:
                fields["local_map"] = maps[m]
            out.append(_frozen(Percept, fields))
        return out


_new = object.__new__
_set = object.__setattr__


def _frozen(cls: type[T], fields: dict[str, object]) -> T:
    """An instance of the frozen dataclass ``cls`` with these fields, its ``__dict__`` set
    in one step (a third of the cost of the generated ``__init__``; no checks)."""
    obj = _new(cls)
    _set(obj, "__dict__", fields)
    return obj


# ``_blobs`` unpacks the blob table's first nine columns in this order
assert (ms.B_COLOUR, ms.B_PIXELS, ms.B_AREA, ms.B_ROW, ms.B_COL, ms.B_NEAR, ms.B_GRIP,
        ms.B_BEARING, ms.B_DIST) == tuple(range(9))


def _blobs(table: np.ndarray) -> tuple[Blob, ...]:
    """The ``Blob`` of every row of the frames' blob table (a frame may have a hundred).

    The table is converted to Python numbers in one call, so each blob costs one tuple
    (a dozen numpy calls per step cost more than the few blobs' conversions).
    """
    make = _tuple_new
    return tuple([make(Blob, (int(colour), int(pixels), area, row, col, bearing, dist,
                              near != 0.0, grip != 0.0))
                  for colour, pixels, area, row, col, near, grip, bearing, dist
                  in table[:, :9].tolist()])


_tuple_new = tuple.__new__


def percept_dict(p: Percept, colours: tuple[str, ...] | list[str]) -> dict[str, object]:
    """A percept as plain JSON-ready data (colour codes and names)."""
    def num(x: float) -> float | None:
        return None if math.isnan(x) else float(x)

    return {
        "bz": {name: float(v) for name, v in zip(colours, p.bz, strict=True)},
        "wall_left": p.wall_left, "wall_right": p.wall_right,
        "robot_left": p.robot_left, "robot_right": p.robot_right,
        "robot_fraction": float(p.robot_fraction),
        "carrying": None if p.carrying is None else colours[p.carrying],
        "blobs": [{"colour": colours[b.colour], "pixels": b.pixels, "area": float(b.area),
                   "row": float(b.row), "col": float(b.col), "bearing": num(b.bearing),
                   "distance": num(b.distance), "near_robot": b.near_robot,
                   "touches_gripper": b.touches_gripper} for b in p.blobs],
    }


def blob_ids(labels: np.ndarray, calibration: Calibration) -> np.ndarray:
    """Blob number of every pixel of label images (N, H, W) (1-based, in the order of
    ``Percept.blobs``; 0 off the pucks), for drawings and tests."""
    ids = np.zeros(labels.shape, dtype=np.int32)
    ms.measure_labels(calibration, labels, ids=ids)
    return ids
