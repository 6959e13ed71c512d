"""Per-pixel tables of one camera, computed once per camera config (paper III-A, SPEC 2).

The paper calibrated its lens with OCamCalib "so as to determine the three-dimensional ray
corresponding to each image pixel", intersected the rays with the ground plane, and used the
ground points for distances and the ground area of every pixel. This module builds those
tables from a lens model and the mounting, plus the image regions the behaviours read:
the backup zone BZ, the two avoidance zones split left/right at the meridian, the
gripper-centre sample and the gripper rows.

Robot frame: x forward, y left, z up, origin at the hull centre on the floor. The camera
sits on the centre line ``robots.camera_setback`` behind the hull's front edge (the code's
body origin), ``mount_height`` up, pitched down. The own hull hides the floor behind its
front edge; the own gripper hides what the code's gripper-body mask hides: the image of the
pocket (where a held puck may show) but for its *hole*, through which the camera reads the
carried colour: the part every held puck covers, or (``camera.self_view = held_puck``) the
whole image of a puck held at the pocket's back, as the real robots see it.

Ground area of a pixel: the area of the floor quadrilateral whose corners are the ground
points of the pixel's four corner rays (corner rays that miss the floor are cut at
``GROUND_RANGE``). Summed over a blob this is the blob's size in the paper's sense; it is
exact for flat objects, and for pucks of real height it overestimates with distance,
because the puck's top face is imaged where the ground plane lies farther away (for the
default 0.6 cm puck about 1.3x at 13 cm and 1.8x at 40 cm ahead of the camera).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from patchsort.camera.lens import Lens, lens_for
from patchsort.camera.zones import angular_scale, backup_zone, camera_frame
from patchsort.config import Config, ConfigError
from patchsort.world.bodies import RobotGeometry

GROUND_RANGE = 1000.0  # cm: corner rays beyond the horizon are cut here for pixel areas
#: bits of the per-pixel zone table ``Calibration.zones``: which counts a pixel is in (the
#: renderer and ``camera.measure`` count labels by them)
Z_WALL_L, Z_WALL_R, Z_ROBOT_L, Z_ROBOT_R, Z_BZ, Z_GRIP = 1, 2, 4, 8, 16, 32


@dataclass(frozen=True, eq=False)
class Calibration:
    """The geometry of one camera config, per pixel. Arrays are (H, W) unless noted.

    The renderer's own tables (its parameters, pixel classes, rim tiles) are built from
    this by ``render_tables.build_render_tables``; ``camera_for(config).calibration``
    (``camera.cache``) keeps the calibration of a config.

    Attributes:
        ray: (H, W, 3) unit ray of each pixel centre in the robot frame.
        valid: inside the image circle (theta <= fov/2).
        visible: valid and not hidden by the own hull or gripper.
        has_ground: the ray hits the floor in front of the camera.
        ground: (H, W, 2) ground point (x, y) in the robot frame, NaN without one.
        ground_area: cm^2 of floor imaged by the pixel, 0 without a ground point.
        bz: the backup zone BZ; ``bz_index`` its flat pixel indices.
        wall_left, wall_right, robot_left, robot_right: flat indices of the avoidance
            zones' pixels, split at the meridian (left = image left = the robot's left).
        gripper_centre: flat indices of the pixels sampled for the carried colour.
        gripper_rows: (H,) rows from the first one imaging the own gripper pocket down.
        meridian: column of the principal point (the image's vertical centre line).
        robot_filter_px: blob-to-ROBOT distance below which blobs are dropped, px.
        hysteresis_px: colour-seek's target shift limit, px (``angular_scale``).
        colours: the puck colour names (label ``PUCK0 + k`` is ``colours[k]``).
        flat_ground, flat_area, flat_has_ground: ``ground`` (0 without one),
            ``ground_area`` and ``has_ground`` as contiguous (H*W, ...) arrays, the form
            the compiled kernels read.
        zones: (H*W,) uint8 bits ``Z_*``: the zones of ``camera.measure`` a pixel is in,
            so the renderer keeps the zone counts as it draws.
    """

    width: int
    height: int
    lens: Lens
    camera_x: float
    camera_height: float
    pitch: float
    ray: np.ndarray
    valid: np.ndarray
    visible: np.ndarray
    has_ground: np.ndarray
    ground: np.ndarray
    ground_area: np.ndarray
    bz: np.ndarray
    bz_index: np.ndarray
    wall_zone: np.ndarray
    robot_zone: np.ndarray
    wall_left: np.ndarray
    wall_right: np.ndarray
    robot_left: np.ndarray
    robot_right: np.ndarray
    gripper_centre: np.ndarray
    gripper_rows: np.ndarray
    meridian: float
    robot_filter_px: float
    hysteresis_px: float
    colours: tuple[str, ...]
    flat_ground: np.ndarray
    flat_area: np.ndarray
    flat_has_ground: np.ndarray
    zones: np.ndarray

    @property
    def shape(self) -> tuple[int, int]:
        return (self.height, self.width)

    @property
    def ground_distance(self) -> np.ndarray:
        """Distance of each ground point from the camera, cm (inf without one)."""
        d = np.hypot(self.ground[..., 0] - self.camera_x, self.ground[..., 1])
        return np.where(self.has_ground, d, np.inf)

    def to_camera(self, xyz: np.ndarray) -> np.ndarray:
        """Camera-frame directions of robot-frame points (..., 3)."""
        p = np.asarray(xyz, float) - (self.camera_x, 0.0, self.camera_height)
        return camera_frame(p, self.pitch)

    def project(self, xyz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pixel (row, col) where robot-frame points (..., 3) are imaged."""
        return self.lens.project(self.to_camera(xyz))


def check_mounting(config: Config) -> None:
    """The camera must sit on the robot: above the floor and no higher than the hull."""
    cam, rob = config.camera, config.robots
    if cam.mount_height > rob.height:
        raise ConfigError(f"camera.mount_height: {cam.mount_height:g} puts the camera above "
                          f"the robot (robots.height = {rob.height:g}); allowed 0 < "
                          f"mount_height <= robots.height")


def robot_frame_rays(lens: Lens, rows: np.ndarray, cols: np.ndarray, pitch: float) -> np.ndarray:
    """Unit rays in the robot frame for pixel coordinates (any shape)."""
    r = lens.rays(rows, cols)
    sp, cp = math.sin(pitch), math.cos(pitch)
    xc, yc, zc = r[..., 0], r[..., 1], r[..., 2]
    return np.stack([-sp * yc + cp * zc, -xc, -cp * yc - sp * zc], axis=-1)


def _ground_points(ray: np.ndarray, cam_x: float, cam_h: float,
                   limit: float = np.inf) -> tuple[np.ndarray, np.ndarray]:
    """Floor intersections (..., 2) of rays from the camera; rays missing the floor within
    ``limit`` are cut at that horizontal range (their flag is False)."""
    down = ray[..., 2] < 0
    t = np.where(down, cam_h / np.where(down, -ray[..., 2], 1.0), np.inf)
    horiz = np.hypot(ray[..., 0], ray[..., 1])
    t = np.minimum(t, limit / np.maximum(horiz, 1e-12))
    with np.errstate(invalid="ignore"):  # inf * 0 on a ray with no floor and a zero x or
        # y (a principal point on a pixel corner): NaN, the value of a pixel without floor
        pts = np.stack([cam_x + t * ray[..., 0], t * ray[..., 1]], axis=-1)
    return pts, down


def _quad_area(g: np.ndarray) -> np.ndarray:
    """Shoelace area of the quads formed by a (H+1, W+1, 2) grid of corner points."""
    a, b, c, d = g[:-1, :-1], g[:-1, 1:], g[1:, 1:], g[1:, :-1]
    x = [a[..., 0], b[..., 0], c[..., 0], d[..., 0]]
    y = [a[..., 1], b[..., 1], c[..., 1], d[..., 1]]
    s = sum(x[i] * y[(i + 1) % 4] - x[(i + 1) % 4] * y[i] for i in range(4))
    return 0.5 * np.abs(s)


def build_calibration(config: Config) -> Calibration:
    """Compute every table of ``config``'s camera (``camera_for(config).calibration``
    keeps it)."""
    check_mounting(config)
    cam = config.camera
    lens = lens_for(cam)
    geom = RobotGeometry.from_config(config)
    h, w = cam.height, cam.width
    pitch = math.radians(cam.pitch_deg)
    cam_x, cam_h = geom.camera_x, cam.mount_height
    rows, cols = np.mgrid[0:h, 0:w].astype(float)
    ray = robot_frame_rays(lens, rows, cols, pitch)
    cam_ray = lens.rays(rows, cols)
    back_r, back_c = lens.project(cam_ray)  # beyond the lens's range the inverse folds over
    valid = ((np.arccos(np.clip(cam_ray[..., 2], -1, 1)) <= lens.fov / 2 + 1e-12)
             & (np.hypot(back_r - rows, back_c - cols) < 0.1))
    floor, down = _ground_points(ray, cam_x, cam_h)
    pocket, hole = _pocket(config, geom, ray)
    # rays pointing back, or down onto the floor behind the hull's front edge, meet the own
    # hull; the own gripper's body hides its pocket but for the hole
    into_hull = (ray[..., 0] < 0) | (down & (floor[..., 0] < geom.front)) | (pocket & ~hole)
    has_ground = valid & down & ~into_hull
    ground = np.where(has_ground[..., None], floor, np.nan)
    cr, cc = np.mgrid[0:h + 1, 0:w + 1].astype(float) - 0.5
    corners, _ = _ground_points(robot_frame_rays(lens, cr, cc, pitch), cam_x, cam_h,
                                GROUND_RANGE)
    area = np.where(has_ground, _quad_area(corners), 0.0)
    meridian = lens.projection.col0

    on_floor = np.where(down[..., None], floor - (cam_x, 0.0), np.nan)
    cb = config.controller.colour_back_up
    bz = backup_zone(cb, on_floor, valid, hole)
    if not bz.any():
        raise ConfigError(f"camera: sees none of BZ's floor (what the paper's camera images "
                          f"in rows {cb.bz_row_start}-{cb.bz_row_end}, {cb.bz_width} px wide: "
                          "controller.colour_back_up); aim or place the camera to see it")
    px = angular_scale(lens)  # the paper camera's pixels in this lens's
    zx = cam_x + config.controller.steer_away.zone_offset
    dist = np.hypot(ground[..., 0] - zx, ground[..., 1])
    sa = config.controller.steer_away
    wall_zone = has_ground & (dist <= sa.wall_zone_radius)
    robot_zone = has_ground & (dist <= sa.robot_zone_radius)
    left, right = cols < meridian, cols > meridian

    def flat(mask: np.ndarray) -> np.ndarray:
        return np.flatnonzero(mask).astype(np.int64)

    visible = valid & ~into_hull
    gripper_centre = _gripper_sample(config, geom, ray, visible)
    if not len(gripper_centre):
        raise ConfigError("camera: sees no part of a held puck's top, so no robot could read "
                          "its carried colour (camera.gripper_sample_radius about the "
                          "pocket's centre); aim or place the camera to see the gripper")
    gripper_rows = np.zeros(h, dtype=bool)
    if (pocket & valid).any():
        gripper_rows[int(np.flatnonzero((pocket & valid).any(axis=1))[0]):] = True
    return Calibration(
        width=w, height=h, lens=lens, camera_x=cam_x, camera_height=cam_h, pitch=pitch,
        ray=ray, valid=valid, visible=visible, has_ground=has_ground, ground=ground,
        ground_area=area, bz=bz, bz_index=flat(bz), wall_zone=wall_zone,
        robot_zone=robot_zone, wall_left=flat(wall_zone & left),
        wall_right=flat(wall_zone & right), robot_left=flat(robot_zone & left),
        robot_right=flat(robot_zone & right), gripper_centre=gripper_centre,
        gripper_rows=gripper_rows, meridian=float(meridian),
        robot_filter_px=config.controller.colour_seek.robot_filter_px * px,
        hysteresis_px=config.controller.colour_seek.hysteresis_px * px,
        colours=tuple(config.pucks.colours),
        flat_ground=np.ascontiguousarray(np.nan_to_num(ground).reshape(-1, 2)),
        flat_area=np.ascontiguousarray(area.ravel()),
        flat_has_ground=np.ascontiguousarray(has_ground.ravel()),
        zones=_zone_bits(wall_zone & left, wall_zone & right, robot_zone & left,
                         robot_zone & right, bz, gripper_centre))


def _zone_bits(wall_l: np.ndarray, wall_r: np.ndarray, robot_l: np.ndarray,
               robot_r: np.ndarray, bz: np.ndarray, gripper: np.ndarray) -> np.ndarray:
    """(H*W,) uint8: each pixel's ``Z_*`` bits (masks (H, W); gripper: indices)."""
    bits = np.zeros(wall_l.size, dtype=np.uint8)
    for mask, bit in ((wall_l, Z_WALL_L), (wall_r, Z_WALL_R),
                      (robot_l, Z_ROBOT_L), (robot_r, Z_ROBOT_R),
                      (bz, Z_BZ)):
        bits[mask.ravel()] |= bit
    bits[gripper] |= Z_GRIP
    return bits


def _plane_points(ray: np.ndarray, cam_x: float, cam_h: float, z: float) -> np.ndarray:
    """Where rays from the camera cross the plane at height ``z`` (..., 2); NaN where they
    do not (rays not pointing down toward it)."""
    down = ray[..., 2] < 0
    t = np.where(down, (z - cam_h) / np.where(down, ray[..., 2], -1.0), np.nan)
    return np.stack([cam_x + t * ray[..., 0], t * ray[..., 1]], axis=-1)


def _axis_distance(top: np.ndarray, floor: np.ndarray, x: float) -> np.ndarray:
    """Least horizontal distance from the vertical through (x, 0) of each ray's path
    between its crossings ``top`` and ``floor`` (..., 2) of two planes (inf: NaN points,
    rays not pointing down)."""
    a, d = top - (x, 0.0), floor - top
    t = np.clip(-(a * d).sum(-1) / np.maximum((d * d).sum(-1), 1e-18), 0.0, 1.0)
    near = np.hypot(*np.moveaxis(a + t[..., None] * d, -1, 0))
    return np.nan_to_num(near, nan=np.inf)


def _pocket(config: Config, geom: RobotGeometry, ray: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray]:
    """(pocket, hole) masks (H, W): rays meeting the volume a held puck may occupy (the
    pocket's disc, a puck's height tall), and those through which the held puck is seen,
    the *hole* (inside the pocket). A ray meets an upright cylinder where its path between
    the two planes comes within the cylinder's radius of its axis. The pocket outside
    the hole is the own gripper's body (hidden).

    ``camera.self_view`` picks the hole. ``code``: the disc on the held puck's top that
    every puck in the pocket covers (radius 2 r - R about the pocket's centre), which
    hides the held puck's near side. ``held_puck``: the whole image of a puck at the
    pocket's back (its centre R - r behind the pocket's centre), top and side down to its
    bottom edge, as the real robots' gripperHole masks show it
    (docs/fidelity/selfview.md)."""
    cx, big_r = geom.gripper_centre, geom.gripper_radius
    r, z = config.pucks.radius, config.pucks.height
    cam_x, cam_h = geom.camera_x, config.camera.mount_height
    top = _plane_points(ray, cam_x, cam_h, z)
    floor = _plane_points(ray, cam_x, cam_h, 0.0)
    pocket = _axis_distance(top, floor, cx) <= big_r
    if config.camera.self_view == "held_puck":
        hole = _axis_distance(top, floor, cx - (big_r - r)) <= r
    else:
        a = top - (cx, 0.0)
        hole = np.nan_to_num(np.hypot(*np.moveaxis(a, -1, 0)), nan=np.inf) <= 2 * r - big_r
    return pocket, hole & pocket


def _gripper_sample(config: Config, geom: RobotGeometry, ray: np.ndarray,
                    visible: np.ndarray) -> np.ndarray:
    """The pixels the carried colour is read from (flat indices). ``camera.self_view =
    code``: a small disc on the plane of a held puck's top, at the pocket's centre, which
    any puck the pocket holds covers. ``held_puck``: the whole visible hole, as the code
    reads the gripperHole (a held puck at the pocket's back covers all of it)."""
    cam = config.camera
    if cam.self_view == "held_puck":
        _, hole = _pocket(config, geom, ray)
        return np.flatnonzero(visible & hole).astype(np.int64)
    top = _plane_points(ray, geom.camera_x, cam.mount_height, config.pucks.height)
    dist = np.hypot(top[..., 0] - geom.gripper_centre, top[..., 1])
    sample = visible & (np.nan_to_num(dist, nan=np.inf) <= cam.gripper_sample_radius)
    return np.flatnonzero(sample).astype(np.int64)
