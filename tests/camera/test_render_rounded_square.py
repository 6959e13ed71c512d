"""The camera sees the rounded square's walls (``table.shape = "rounded_square"``): frames
at its corners and sides against a plain numpy oracle of the rim, and the renderer's tiled
rim test against its pixel-by-pixel one on poses all along the square's rim."""

from __future__ import annotations

import math

import numpy as np
import pytest

from patchsort.camera import render_tables as rt
from patchsort.camera.cache import camera_for
from patchsort.camera.calibration import Calibration
from patchsort.camera.render import render_labels
from patchsort.config import Config, TableConfig
from patchsort.labels import FLOOR, MASKED, WALL
from patchsort.world.arena import wall_distance

SQUARE = {"table.shape": "rounded_square"}
EPS = 1e-7  # pixels this close to the rim or to the wall's top are left out of the oracle


def square(**camera: object) -> Config:
    return Config.paper().with_overrides({**SQUARE, **{f"camera.{k}": v
                                                       for k, v in camera.items()}})


def exit_distance(table: TableConfig, x: float, y: float, ux: np.ndarray,
                  uy: np.ndarray) -> np.ndarray:
    """Horizontal distance from an inside point along (ux, uy) to the rim, by bisection on
    ``wall_distance`` (concave along a line in a convex table: one crossing)."""
    lo, hi = np.zeros(len(ux)), np.full(len(ux), table.diameter)
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        inside = wall_distance(table, x + mid * ux, y + mid * uy) > 0.0
        lo, hi = np.where(inside, mid, lo), np.where(inside, hi, mid)
    return 0.5 * (lo + hi)


def oracle(cfg: Config, cal: Calibration, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(labels, decided) of an empty table seen from ``pose``: a floor ray is WALL where its
    ground point lies on or beyond the rim; a ray at or above the horizon is WALL where it
    meets the rim below the wall's top; ``decided`` leaves out the pixels within EPS of
    either boundary, where rounding may go either way."""
    t = cfg.table
    ox, oy, hd = pose
    c, s = math.cos(hd), math.sin(hd)
    kind = camera_for(cfg).render_tables.kind.reshape(cal.height, cal.width)
    out = np.full(kind.shape, MASKED, dtype=np.uint8)
    decided = np.ones(kind.shape, dtype=bool)
    floor = kind == rt.KIND_FLOOR_RAY
    gx, gy = cal.ground[floor, 0], cal.ground[floor, 1]
    f = wall_distance(t, ox + c * gx - s * gy, oy + s * gx + c * gy)
    out[floor] = np.where(f <= 0.0, WALL, FLOOR)
    decided[floor] = np.abs(f) > EPS
    up = kind == rt.KIND_UP_RAY
    if up.any():
        rx, ry, rz = cal.ray[up, 0], cal.ray[up, 1], cal.ray[up, 2]
        hn = np.hypot(rx, ry)
        cx, cy = ox + c * cal.camera_x, oy + s * cal.camera_x
        d = exit_distance(t, cx, cy, (c * rx - s * ry) / hn, (s * rx + c * ry) / hn)
        top = cal.camera_height + d * rz / hn - t.wall_height
        out[up] = np.where(top <= 0.0, WALL, MASKED)
        decided[up] = np.abs(top) > EPS
    return out, decided


def corner_poses() -> np.ndarray:
    """Poses facing each corner from near it, along a side, and off the stadium's floor."""
    half, r = 93.5, 15.5
    poses = []
    for sx in (1.0, -1.0):
        for sy in (1.0, -1.0):
            heading = math.atan2(sy, sx)
            for back in (12.0, 25.0, 45.0):  # on the diagonal, facing the corner
                d = (half - r) + r / math.sqrt(2) - back
                poses.append((sx * d * 0.9, sy * d * 1.1, heading))
            poses.append((sx * 70.0, sy * 85.0, heading + sx * 0.6))  # beside the top side
    poses.append((0.0, 75.0, math.pi / 2))  # where the stadium has no floor: facing a side
    return np.array(poses)


@pytest.mark.parametrize("camera", [{}, {"mount_height": 4.0}, {"width": 80, "height": 60}])
def test_corner_frames_show_the_rounded_squares_walls(camera: dict[str, object]) -> None:
    """Every decided pixel of a frame at the corners is the oracle's label (the camera above
    the rim; below its top, where rays above the horizon meet the wall; a small image)."""
    cfg = square(**camera)
    cal = camera_for(cfg).calibration
    poses = corner_poses()
    frames = render_labels(camera_for(cfg).render_tables, poses, np.full(len(poses), -1),
                           np.zeros((0, 2)), np.zeros(0, int), poses[:0])
    for k, pose in enumerate(poses):
        expected, decided = oracle(cfg, cal, pose)
        assert (~decided).sum() < 5, k
        assert np.array_equal(frames[k][decided], expected[decided]), (k, pose)
        assert (frames[k] == WALL).sum() > 0.05 * (frames[k] != MASKED).sum(), k
    if camera.get("mount_height") == 4.0:  # rays above the horizon were tested
        assert (camera_for(cfg).render_tables.kind == rt.KIND_UP_RAY).sum() > 100


def test_the_stadium_and_the_square_show_different_walls_at_one_pose() -> None:
    """Facing the square's top side from y = 40: the stadium's rim is 15 cm away, the
    square's 53 cm: the square shows more floor."""
    pose = np.array([[0.0, 40.0, math.pi / 2]])
    none = np.zeros((0, 2))
    seen = {}
    for shape in ("stadium", "rounded_square"):
        cfg = Config.paper().with_overrides({"table.shape": shape})
        frame = render_labels(camera_for(cfg).render_tables, pose, np.full(1, -1), none,
                              np.zeros(0, int), pose[:0])
        seen[shape] = int((frame == FLOOR).sum())
    assert seen["rounded_square"] > 1.2 * seen["stadium"]


def square_rim_poses(rng: np.random.Generator, n: int) -> np.ndarray:
    """Poses all over the square, half within a few cm of its rim (some just outside)."""
    t = square().table
    cx, cy = t.core
    x, y = rng.uniform(-93.5, 93.5, (2, n))
    near = rng.random(n) < 0.5
    # the nearest point of the core rectangle, and the outward normal from it
    px, py = np.clip(x, -cx, cx), np.clip(y, -cy, cy)
    nx, ny = x - px, y - py
    d = np.hypot(nx, ny)
    flat = d < 1e-9  # inside the core rectangle: push out toward the nearest side
    toward_x = np.abs(x) - cx > np.abs(y) - cy
    nx = np.where(flat, np.where(toward_x, np.sign(x), 0.0), nx / np.maximum(d, 1e-9))
    ny = np.where(flat, np.where(toward_x, 0.0, np.sign(y)), ny / np.maximum(d, 1e-9))
    px = np.where(flat & toward_x, np.sign(x) * cx, px)
    py = np.where(flat & ~toward_x, np.sign(y) * cy, py)
    to = t.corner + rng.uniform(-4.0, 0.3, n)
    x, y = np.where(near, px + nx * to, x), np.where(near, py + ny * to, y)
    return np.column_stack([x, y, rng.uniform(-np.pi, np.pi, n)])


@pytest.mark.parametrize("camera", [{}, {"mount_height": 3.0, "pitch_deg": -10.0}])
def test_square_rim_tiles_agree_with_the_pixel_test(camera: dict[str, object]) -> None:
    """The tiled rim test labels the floor exactly as testing every floor pixel does on the
    square too (its wall distance is 1-Lipschitz and the square convex, as the tiles need)."""
    cal = camera_for(square(**camera)).render_tables
    poses = square_rim_poses(np.random.default_rng(19), 400)
    assert (np.abs(wall_distance(square().table, poses[:, 0], poses[:, 1])) < 4.0).mean() > 0.4
    none, own = np.zeros((0, 2)), np.full(len(poses), -1)
    tiled = render_labels(cal, poses, own, none, np.zeros(0, int), poses[:0])
    pixels = render_labels(cal, poses, own, none, np.zeros(0, int), poses[:0], brute=True)
    assert (tiled == WALL).any() and tiled.tobytes() == pixels.tobytes()
