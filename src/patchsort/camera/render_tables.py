"""The renderer's static tables, built once per camera config from its calibration.

``Calibration`` holds the camera's geometry (rays, ground points, zones). The compiled
renderer (``camera.render``) reads that geometry in the forms it wants: its scalars as a
typed ``RenderParams``, each pixel's class ``KIND_*``, the floor rays ordered from the
farthest ground point, and the floor rays grouped in tiles of nearby ground points for the
rim test. This module builds them, as a typed ``RenderTables``. It lives beside
``render.py`` rather than in it to keep the kernels' module short.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple, get_type_hints

import numpy as np

from patchsort.camera.calibration import Calibration
from patchsort.config import Config
from patchsort.labels import FLOOR, MASKED
from patchsort.world.bodies import RobotGeometry

# pixel kinds of the static table
KIND_FLOOR_RAY = 0  # ray hits the floor in front of the camera
KIND_MASKED = 1  # outside the image circle or into the own hull: never drawn on
KIND_UP_RAY = 2  # at or above the horizon, may still hit the rim (camera below its top)
KIND_SKY = 3  # at or above the horizon, over the rim: MASKED unless a robot is in the way


class RenderParams(NamedTuple):
    """The scalars the compiled kernels read: mounting, lens, image, puck and table sizes.

    The kernels read the fields by name from its record form (``params_record``): a
    NamedTuple argument would cost the dispatcher of ``render.render_frames`` about 5 us a
    call (it types a tuple field by field, an array by its dtype at once), 2-3 % of a
    3-robot frame set; a record of the same fields reads alike and passes as an array.

    Attributes:
        camera_x, camera_height: the camera's x and height in the robot frame, cm.
        sin_pitch, cos_pitch: of the camera's pitch (negative: looking down).
        theta0, row0, col0, c, d, e: the lens's projection (``lens.Projection``): the
            polynomial's angle offset, the principal point, and the affine part.
        theta_max: half the lens's field of view, rad.
        height, width: the image size, px.
        puck_radius, puck_height: cm.
        colour_radius: the radius of the coloured disc on a puck's top, cm; 0: the whole
            puck is coloured (``pucks.colour_diameter`` None).
        end_centre, end_radius, core_y: the rim, a rounded rectangle (``world.arena``): its
            corner circles' centres (+-end_centre, +-core_y) and radius; the stadium's
            core_y is 0.
        wall_height: the rim's height, cm.
    """

    camera_x: float
    camera_height: float
    sin_pitch: float
    cos_pitch: float
    theta0: float
    row0: float
    col0: float
    c: float
    d: float
    e: float
    theta_max: float
    height: int
    width: int
    puck_radius: float
    puck_height: float
    colour_radius: float
    end_centre: float
    end_radius: float
    core_y: float
    wall_height: float


TILE_SIZE = 16  # px: the largest tile; tiles are halved while their ground spread is wide
TILE_SPREAD = 0.3  # a tile's ground radius may be this fraction of its nearest distance


class Tiles(NamedTuple):
    """Floor-ray pixels in tiles of nearby ground points (``render._floor_walls``).

    A tuple, so that the compiled kernels take it as one argument.

    Attributes:
        start: (T+1,) int64 offsets of each tile's pixels in ``pix``.
        pix: int64 flat pixel indices, tile after tile.
        centre: (T, 2) centre of each tile's ground points.
        radius: (T,) radius about ``centre`` holding the tile's ground points.
        reach: (T,) the tile's farthest ground distance from the camera; tiles are
            ordered by it, farthest first.
        wall_n: (T, 2) int64 number of the tile's pixels in the left and right wall zones.
        beyond: int64 floor-ray pixels in no tile: those farther from the camera than the
            table's diameter (WALL from anywhere inside the table).
    """

    start: np.ndarray
    pix: np.ndarray
    centre: np.ndarray
    radius: np.ndarray
    reach: np.ndarray
    wall_n: np.ndarray
    beyond: np.ndarray


@dataclass(frozen=True, eq=False)
class RenderTables:
    """Everything ``render.render_frames`` reads that does not change between frames.

    Flat arrays are over the H*W pixels in row-major order.

    Attributes:
        height, width: the image size, px.
        n_colours: the number of puck colours (the count table has 2 columns each).
        params: the camera mounting, lens, image, puck and table sizes.
        param_record: ``params`` as the kernels read it (``params_record``).
        coef: the lens's polynomial theta -> image radius, lowest power first.
        boxes: (B, 6) a robot's solid parts in its frame: x0, y0, x1, y1, z0, z1 (hull
            first, then the gripper's sides).
        spheres: (B, 4) their bounding spheres: centre x, y, z and radius.
        kind: (H*W,) uint8 pixel class ``KIND_*``.
        base: (H*W,) uint8 the frame before anything is drawn: FLOOR on floor rays,
            MASKED elsewhere.
        far_order: int64 floor-ray pixels from the farthest ground point inward.
        tiles: the floor-ray pixels in tiles, for the rim test.
        up_index: int64 pixels of kind ``KIND_UP_RAY``.
        ray: (H*W, 3) unit ray of each pixel in the robot frame.
        ground: (H*W, 2) ground point of each pixel (0 without one).
        grho: (H*W,) ground point's distance from the camera (inf without one).
        zones: (H*W,) uint8 the calibration's zone bits ``Z_*``.
    """

    height: int
    width: int
    n_colours: int
    params: RenderParams
    param_record: np.ndarray
    coef: np.ndarray
    boxes: np.ndarray
    spheres: np.ndarray
    kind: np.ndarray
    base: np.ndarray
    far_order: np.ndarray
    tiles: Tiles
    up_index: np.ndarray
    ray: np.ndarray
    ground: np.ndarray
    grho: np.ndarray
    zones: np.ndarray


def build_render_tables(config: Config, calib: Calibration) -> RenderTables:
    """The render tables of ``calib``, the calibration of ``config``'s camera
    (``camera_for(config).render_tables`` keeps them)."""
    h, w = calib.height, calib.width
    table = config.table
    kind = np.full(h * w, KIND_MASKED, dtype=np.uint8)
    kind[calib.has_ground.ravel()] = KIND_FLOOR_RAY
    up = (calib.visible & ~calib.has_ground).ravel()  # the unhidden rays not down on the floor
    kind[up] = KIND_UP_RAY if calib.camera_height <= table.wall_height else KIND_SKY
    grho = calib.ground_distance
    left = _mask(calib.wall_left, calib.shape)
    right = _mask(calib.wall_right, calib.shape)
    boxes = robot_boxes(RobotGeometry.from_config(config))
    params = _render_params(config, calib)
    return RenderTables(
        height=h, width=w, n_colours=len(calib.colours),
        params=params, param_record=params_record(params),
        coef=np.ascontiguousarray(calib.lens.projection.coef, dtype=float),
        boxes=boxes, spheres=box_spheres(boxes), kind=kind,
        base=np.where(kind == KIND_FLOOR_RAY, FLOOR, MASKED).astype(np.uint8),
        far_order=_far_first(grho.ravel()),
        tiles=_floor_tiles(calib.ground, grho, left, right,
                           table.diameter),
        up_index=np.flatnonzero(kind == KIND_UP_RAY).astype(np.int64),
        ray=np.ascontiguousarray(calib.ray.reshape(-1, 3)), ground=calib.flat_ground,
        grho=np.ascontiguousarray(grho.ravel()), zones=calib.zones)


def _mask(index: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Boolean (H, W) mask of flat pixel indices."""
    out = np.zeros(shape[0] * shape[1], dtype=bool)
    out[index] = True
    return out.reshape(shape)


def robot_boxes(geom: RobotGeometry) -> np.ndarray:
    """Solid parts of a robot as seen by others: hull and the gripper's sides (B, 6)."""
    hull = (*geom.hull, 0.0, geom.height)
    sides = [(*side, 0.0, geom.gripper_height) for side in geom.gripper_boxes]
    return np.array([hull, *sides], dtype=float)


def box_spheres(boxes: np.ndarray) -> np.ndarray:
    """Bounding sphere (centre x, y, z and radius) of each box (B, 6)."""
    lo, hi = boxes[:, [0, 1, 4]], boxes[:, [2, 3, 5]]
    return np.column_stack([(lo + hi) / 2, np.linalg.norm(hi - lo, axis=1) / 2])


def _floor_tiles(ground: np.ndarray, grho: np.ndarray, wall_l: np.ndarray,
                 wall_r: np.ndarray, diameter: float) -> Tiles:
    """Floor-ray pixels in tiles for the renderer's rim test (``render._floor_walls``).

    Pixels whose ground point lies farther from the camera than the table's ``diameter``
    (plus a hair) are left out, as ``beyond``: from inside the table they always show
    WALL. The others are grouped in square image tiles, halved until their ground points
    lie within ``TILE_SPREAD`` of their nearest distance from a centre. Tiles are ordered
    by their farthest ground point, farthest first (ties: in image order).
    """
    h, w = grho.shape
    limit = diameter * (1.0 + 1e-9) + 1e-6
    flat = grho.ravel()
    beyond = np.flatnonzero(np.isfinite(flat) & (flat > limit)).astype(np.int64)
    grho = np.where(grho > limit, np.inf, grho)
    found: list[tuple[np.ndarray, float, float, float, float, int, int]] = []

    def visit(r0: int, c0: int, size: int) -> None:
        rr, cc = np.nonzero(np.isfinite(grho[r0:r0 + size, c0:c0 + size]))
        if rr.size == 0:
            return
        rr, cc = rr + r0, cc + c0
        pts = ground[rr, cc]
        centre = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
        radius = float(np.sqrt(((pts - centre) ** 2).sum(axis=1)).max())
        near = float(grho[rr, cc].min())
        if size > 1 and radius > TILE_SPREAD * near:
            half = size // 2
            for dr in (0, half):
                for dc in (0, half):
                    visit(r0 + dr, c0 + dc, half)
            return
        pix = (rr * w + cc).astype(np.int64)
        found.append((pix, float(centre[0]), float(centre[1]), radius,
                      float(grho[rr, cc].max()), int(wall_l[rr, cc].sum()),
                      int(wall_r[rr, cc].sum())))

    for r0 in range(0, h, TILE_SIZE):
        for c0 in range(0, w, TILE_SIZE):
            visit(r0, c0, TILE_SIZE)
    order = sorted(range(len(found)), key=lambda k: -found[k][4])
    tiles = [found[k] for k in order]
    start = np.zeros(len(tiles) + 1, dtype=np.int64)
    start[1:] = np.cumsum([len(t[0]) for t in tiles])
    pix = (np.concatenate([t[0] for t in tiles]) if tiles
           else np.zeros(0, dtype=np.int64))
    centre = np.array([(t[1], t[2]) for t in tiles], dtype=float).reshape(-1, 2)
    radius = np.array([t[3] for t in tiles], dtype=float)
    # inflate the radius by a relative hair so it bounds the points despite its rounding
    radius = radius * (1.0 + 1e-12) + 1e-12
    reach = np.array([t[4] for t in tiles], dtype=float)
    wall_n = np.array([(t[5], t[6]) for t in tiles], dtype=np.int64).reshape(-1, 2)
    return Tiles(start, pix, centre, radius, reach, wall_n, beyond)


def _far_first(grho: np.ndarray) -> np.ndarray:
    """Floor-ray pixels ordered from the farthest ground point (stable, so deterministic)."""
    idx = np.flatnonzero(np.isfinite(grho))
    return idx[np.argsort(-grho[idx], kind="stable")].astype(np.int64)


#: the record dtype of ``RenderParams``: its fields, in order, as int64 or float64
PARAMS_DTYPE = np.dtype([(name, np.int64 if kind is int else np.float64)
                         for name, kind in get_type_hints(RenderParams).items()])


def params_record(params: RenderParams) -> np.ndarray:
    """``params`` as a (1,) record array of ``PARAMS_DTYPE``, the form the kernels read
    (``record[0].camera_x``)."""
    return np.array([tuple(params)], dtype=PARAMS_DTYPE)


def _render_params(config: Config, calib: Calibration) -> RenderParams:
    """The scalars of the compiled kernels (as Python floats and ints: one numba type)."""
    lens = calib.lens
    p = lens.projection
    return RenderParams(
        camera_x=float(calib.camera_x), camera_height=float(calib.camera_height),
        sin_pitch=math.sin(calib.pitch), cos_pitch=math.cos(calib.pitch),
        theta0=float(p.theta0), row0=float(p.row0), col0=float(p.col0),
        c=float(p.c), d=float(p.d), e=float(p.e), theta_max=float(lens.fov / 2),
        height=int(calib.height), width=int(calib.width),
        puck_radius=float(config.pucks.radius), puck_height=float(config.pucks.height),
        colour_radius=float(config.pucks.colour_radius),
        end_centre=float(config.table.core[0]), end_radius=float(config.table.corner),
        core_y=float(config.table.core[1]), wall_height=float(config.table.wall_height))
