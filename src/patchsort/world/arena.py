"""The table's rim and the seeded initial placement of pucks and robots (SPEC 1).

Both tables are rounded rectangles: the points within ``corner`` of the rectangle
``|x| <= core_x, |y| <= core_y``. The paper's stadium is the one with ``core_y = 0`` (its
corners are its round ends, ``corner`` half its width); the code's rounded square has four
quarter-circle corners. The distance to the rim is then one line of arithmetic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from patchsort.config import Config, TableConfig
from patchsort.world.bodies import RobotGeometry


def wall_distance(table: TableConfig, x: np.ndarray | float, y: np.ndarray | float) -> np.ndarray:
    """Distance from points to the rim, positive inside the table (exact: 1-Lipschitz)."""
    cx, cy = table.core
    qx = np.abs(np.asarray(x, dtype=float)) - cx
    qy = np.abs(np.asarray(y, dtype=float)) - cy
    # beyond the core rectangle the nearest rim point is on a corner circle; within it
    # (only the square has points there) the nearest straight side is min(-qx, -qy) + corner
    outside = np.hypot(np.maximum(qx, 0.0), np.maximum(qy, 0.0))
    return table.corner - outside - np.minimum(np.maximum(qx, qy), 0.0)


def _rim_arcs(table: TableConfig) -> list[tuple[float, float, float, float]]:
    """The rim's arcs, counter-clockwise from the bottom right: (centre x, centre y, from,
    to angle); the straight sides join one arc's end to the next arc's start."""
    cx, cy = table.core
    h = math.pi / 2
    if table.shape == "stadium":
        return [(cx, 0.0, -h, h), (-cx, 0.0, h, 3 * h)]
    return [(cx, -cy, -h, 0.0), (cx, cy, 0.0, h), (-cx, cy, h, 2 * h),
            (-cx, -cy, 2 * h, 3 * h)]


def rim_polyline(table: TableConfig, offset: float = 0.0) -> np.ndarray:
    """Closed polyline (M, 2) of the rim, pushed outward by ``offset``; first point repeated.

    Each rounded end (stadium) or corner (square) is ``arc_segments`` chords."""
    r = table.corner + offset
    pts = [(x0 + r * math.cos(a), y0 + r * math.sin(a)) for x0, y0, a0, a1 in _rim_arcs(table)
           for a in np.linspace(a0, a1, table.arc_segments + 1)]
    return np.array([*pts, pts[0]], dtype=float)


@dataclass(frozen=True)
class StartPositions:
    """Initial positions: pucks (P, 2) with colour codes (P,), robots (N, 3) as x, y, heading."""

    puck_xy: np.ndarray
    puck_colour: np.ndarray
    robots: np.ndarray


def _uniform_point(rng: np.random.Generator, table: TableConfig,
                   margin: float) -> tuple[float, float]:
    """A uniform point in the table at least ``margin`` from the rim (rejection sampling)."""
    while True:
        x = rng.uniform(-table.size_x / 2, table.size_x / 2)
        y = rng.uniform(-table.size_y / 2, table.size_y / 2)
        if wall_distance(table, x, y) >= margin:
            return float(x), float(y)


def place_pucks(config: Config, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Pucks uniform in the table, none within a diameter of another or a radius of the rim.

    Colours are assigned in blocks (all of colour 0, then colour 1, ...). A draw that cannot
    be placed after 1000 tries is accepted anyway, as in the authors' code; physics resolves it.
    """
    p = config.pucks
    colours = np.repeat(np.arange(len(p.colours)), p.per_colour)
    placed: list[tuple[float, float]] = []
    for _ in range(len(colours)):
        x, y = _uniform_point(rng, config.table, p.radius)
        for _try in range(1000):
            if all((x - a) ** 2 + (y - b) ** 2 >= p.diameter ** 2 for a, b in placed):
                break
            x, y = _uniform_point(rng, config.table, p.radius)
        placed.append((x, y))
    return np.array(placed, dtype=float).reshape(-1, 2), colours.astype(np.int64)


def place_robots(config: Config, rng: np.random.Generator) -> np.ndarray:
    """Robots uniform in the table, rejected while within 2 robot lengths of another robot.

    "Robot length" is the whole outline's, hull and gripper (the code's SRV_LENGTH, 22,
    includes its gripper). The centre keeps the whole outline inside the rim, so no robot
    starts embedded in a wall. After 1000 rejected draws the last draw is accepted.
    """
    geom = RobotGeometry.from_config(config)
    min_d = 2.0 * geom.overall_length
    poses: list[tuple[float, float, float]] = []
    for _ in range(config.robots.count):
        x, y = _uniform_point(rng, config.table, geom.extent)
        for _try in range(1000):
            if all((x - a) ** 2 + (y - b) ** 2 >= min_d ** 2 for a, b, _h in poses):
                break
            x, y = _uniform_point(rng, config.table, geom.extent)
        heading = float(rng.uniform(-math.pi, math.pi))
        poses.append((x, y, heading))
    return np.array(poses, dtype=float).reshape(-1, 3)


def initial_layout(config: Config, puck_rng: np.random.Generator,
                   robot_rng: np.random.Generator) -> StartPositions:
    """The trial's starting layout: the config's explicit ``[layout]`` where given, else random.

    Pucks and robots draw from generators of their own, so an explicit puck layout does not
    change where the robots go, and vice versa.
    """
    if config.layout.pucks is not None:
        names = list(config.pucks.colours)
        xy = np.array([[x, y] for x, y, _ in config.layout.pucks], dtype=float).reshape(-1, 2)
        col = np.array([names.index(c) for _, _, c in config.layout.pucks], dtype=np.int64)
    else:
        xy, col = place_pucks(config, puck_rng)
    if config.layout.robots is not None:
        robots = np.array([[x, y, math.radians(h)] for x, y, h in config.layout.robots],
                          dtype=float).reshape(-1, 3)
    else:
        robots = place_robots(config, robot_rng)
    return StartPositions(xy, col, robots)
