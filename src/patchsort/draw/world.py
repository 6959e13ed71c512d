"""Top view of the table: pucks in their colours, robots with heading, gripper and number.

>>> from patchsort import Config, Simulation
>>> cfg = Config.paper().with_overrides({"controller.name": "wander"})
>>> draw_world(Simulation(cfg, seed=1).state(), cfg).shape
(469, 733, 3)
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from PIL import Image, ImageDraw

from patchsort.config import Config
from patchsort.draw.palette import (
    BACKGROUND_RGB,
    BEHAVIOUR_RGB,
    ROBOT_RGB,
    TABLE_RGB,
    WALL_RGB,
    puck_rgb,
)
from patchsort.world.arena import rim_polyline
from patchsort.world.bodies import RobotGeometry
from patchsort.world.state import WorldState

MARGIN = 3.0  # cm of background around the table
SELECTED_RGB = (255, 0, 255)  # unlike every behaviour tint


class TableView:
    """Maps table coordinates (cm, y up, centre origin) to image pixels (y down)."""

    def __init__(self, config: Config, scale: float) -> None:
        self.scale = scale
        self.half_l = config.table.size_x / 2 + MARGIN
        self.half_w = config.table.size_y / 2 + MARGIN
        self.size = (int(round(2 * self.half_l * scale)) + 1,
                     int(round(2 * self.half_w * scale)) + 1)

    def px(self, x: float, y: float) -> tuple[float, float]:
        """Pixel (column, row) of the table point (x, y)."""
        return ((x + self.half_l) * self.scale, (self.half_w - y) * self.scale)


def _robot_polygons(geom: RobotGeometry, x: float, y: float, h: float,
                    view: TableView) -> list[list[tuple[float, float]]]:
    """Hull, the two shoulder wedges and the pocket's arc (a polyline), in pixels."""
    c, s = math.cos(h), math.sin(h)
    x0, y0, x1, y1 = geom.hull
    shapes = [[(x0, y0), (x1, y0), (x1, y1), (x0, y1)], *geom.shoulders(), geom.arc_points()]
    return [[view.px(x + c * u - s * v, y + s * u + c * v) for u, v in pts] for pts in shapes]


def draw_world(state: WorldState, config: Config, *, scale: float = 4.0,
               behaviours: Sequence[str] | None = None,
               targets: Sequence[tuple[float, float] | None] | None = None,
               label_robots: bool = True, selected: int | None = None) -> np.ndarray:
    """The table seen from above as an (H, W, 3) uint8 RGB array.

    Args:
        state: the world to draw.
        config: for table, puck and robot sizes and colour names.
        scale: pixels per cm.
        behaviours: per robot, the behaviour in control: tints the hull.
        targets: per robot, a table point it is seeking (marked with a ring and a line).
        label_robots: write each robot's index on it.
        selected: index of a robot to outline (the viewer's selection).
    """
    view = TableView(config, scale)
    img = Image.new("RGB", view.size, BACKGROUND_RGB)
    d = ImageDraw.Draw(img)
    rim = [view.px(float(x), float(y)) for x, y in rim_polyline(config.table)]
    d.polygon(rim, fill=TABLE_RGB, outline=WALL_RGB, width=max(1, int(scale / 2)))
    r = config.pucks.radius * scale
    for (x, y), k in zip(state.puck_xy, state.puck_colour, strict=True):
        cx, cy = view.px(float(x), float(y))
        colour = puck_rgb(state.colours[int(k)], int(k))
        d.ellipse([cx - r, cy - r, cx + r, cy + r], fill=colour, outline=(30, 30, 30))
    geom = RobotGeometry.from_config(config)
    for i, ((x, y), h) in enumerate(zip(state.robot_xy, state.robot_heading, strict=True)):
        body = ROBOT_RGB
        if behaviours is not None:
            body = BEHAVIOUR_RGB.get(behaviours[i], ROBOT_RGB)
        hull, left, right, arc = _robot_polygons(geom, float(x), float(y), float(h), view)
        width = 3 if selected == i else 1
        d.polygon(hull, fill=body, outline=SELECTED_RGB if selected == i else (0, 0, 0),
                  width=width)
        for wedge in (left, right):
            d.polygon(wedge, fill=(30, 30, 30))
        d.line(arc, fill=(30, 30, 30), width=max(1, int(scale / 3)))
        cx, cy = view.px(float(x), float(y))
        cam = geom.camera_x
        tip = view.px(float(x) + math.cos(h) * cam, float(y) + math.sin(h) * cam)
        d.line([(cx, cy), tip], fill=(255, 255, 255), width=max(1, int(scale / 3)))
        if targets is not None and targets[i] is not None:
            tx, ty = view.px(*targets[i])  # type: ignore[misc]
            d.line([tip, (tx, ty)], fill=(0, 170, 170), width=1)
            d.ellipse([tx - r * 1.4, ty - r * 1.4, tx + r * 1.4, ty + r * 1.4],
                      outline=(0, 170, 170), width=2)
        if label_robots:
            d.text((cx - 3, cy - 6), str(i), fill=(255, 255, 255))
    return np.asarray(img, dtype=np.uint8)
