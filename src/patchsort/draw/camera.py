"""A robot's camera view for people, as in the paper's figures 1, 3 and 4.

The view under the overlays is the colour view of the label image (pucks in their colours,
other robots blue, walls black, floor white, masked pixels dark grey) or a picture given
with it: the viewer, videos and ``patchsort snapshot`` give the photo-like view
(``photo_view``: the cream table, the pucks' white sides, the own blue gripper). Over it the
backup zone BZ hatched (figure 1); the two avoidance zones shaded, their left and
right halves differently (figure 3b); and, given a percept, the blobs hatched with their
ground areas (cm^2) written under them (figure 4), blobs dropped for being near a robot
crossed out, and the colour-seek target ringed. A pure function of arrays, so the snapshot
command, the viewer and videos share it.
"""

from __future__ import annotations

from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from patchsort.camera.calibration import Calibration
from patchsort.draw.palette import colour_view, label_palette, photo_palette
from patchsort.labels import FLOOR, WALL
from patchsort.percept import Blob, Percept
from patchsort.world.state import WorldState

if TYPE_CHECKING:
    from patchsort.camera.cache import Camera

ZONE_TINT = {  # (robot zone, wall zone) per half: left warm, right cool
    "left": ((255, 190, 60), (230, 120, 0)),
    "right": ((90, 200, 255), (0, 120, 200)),
}
BZ_RGB = (90, 90, 90)


def _zones(rgb: np.ndarray, labels: np.ndarray, calib: Calibration) -> None:
    """Shade the avoidance zones in place, left and right halves in different tints
    (floor and wall pixels only, so pucks and robots keep their colours)."""
    cols = np.arange(calib.width)[None, :]
    plain = (labels == FLOOR) | (labels == WALL)
    for side, half in (("left", cols < calib.meridian), ("right", cols > calib.meridian)):
        robot_tint, wall_tint = ZONE_TINT[side]
        for mask, tint, weight in ((calib.robot_zone & ~calib.wall_zone, robot_tint, 0.25),
                                   (calib.wall_zone, wall_tint, 0.4)):
            sel = mask & half & plain
            rgb[sel] = (rgb[sel] * (1 - weight) + np.array(tint) * weight).astype(np.uint8)


def _hatch(img: np.ndarray, mask: np.ndarray, magnify: int, colour: tuple[int, int, int],
           period: int, slope: int) -> None:
    """Diagonal hatching of ``mask`` (H, W) over the magnified image ``img``."""
    big = np.repeat(np.repeat(mask, magnify, axis=0), magnify, axis=1)
    img[big & _hatch_lines(big.shape, period, slope)] = colour


@lru_cache(maxsize=32)
def _hatch_lines(shape: tuple[int, int], period: int, slope: int) -> np.ndarray:
    """The diagonal line pattern of a picture size (cached: it is most of a frame's cost)."""
    yy, xx = np.mgrid[0:shape[0], 0:shape[1]]
    lines = ((xx + slope * yy) % period) < max(1, period // 4)
    lines.flags.writeable = False
    return lines


def _outline(img: np.ndarray, mask: np.ndarray, magnify: int, colour: tuple[int, int, int]
             ) -> None:
    """Draw the boundary pixels of ``mask`` (H, W) onto the magnified image."""
    big = np.repeat(np.repeat(mask, magnify, axis=0), magnify, axis=1)
    pad = np.pad(big, 1)
    inner = pad[:-2, 1:-1] & pad[2:, 1:-1] & pad[1:-1, :-2] & pad[1:-1, 2:]
    img[big & ~inner] = colour


def photo_view(camera: Camera, labels: np.ndarray, state: WorldState,
               robots: list[int]) -> np.ndarray:
    """The photo-like view (M, H, W, 3) uint8 of robots' label images (M, H, W) of
    ``state``, the state they were rendered from (``camera.look``'s surface image in
    ``draw.palette.photo_palette``'s colours); ``camera``: ``camera_for(config)``."""
    from patchsort.camera.look import photos, robot_poses

    return photos(camera.render_tables, camera.masked_surfaces, photo_palette(state.colours),
                  labels, robot_poses(state, robots), state.puck_xy, state.puck_colour)


def draw_camera(labels: np.ndarray, calibration: Calibration, percept: Percept | None = None,
                *, magnify: int = 4, target: Blob | tuple[float, float] | None = None,
                ids: np.ndarray | None = None, rgb: np.ndarray | None = None) -> np.ndarray:
    """RGB picture (H*magnify, W*magnify, 3) of one label image.

    Args:
        labels: (H, W) label image of ``calibration``'s camera.
        calibration: the camera's tables (zones, BZ, colour names).
        percept: the percept of these labels; its blobs are hatched and annotated.
        magnify: pixel size in the picture.
        target: a blob or (row, col) to ring (colour-seek's target).
        ids: blob numbers of the pixels (``vision.blob_ids``); computed if not given.
        rgb: (H, W, 3) uint8 picture of these labels to draw on (``photo_view``); default
            their colour view.
    """
    if rgb is None:
        rgb = colour_view(labels, label_palette(calibration.colours))
    else:
        rgb = np.array(rgb, dtype=np.uint8)  # the zones are shaded in place
    _zones(rgb, labels, calibration)
    img = np.repeat(np.repeat(rgb, magnify, axis=0), magnify, axis=1)
    _hatch(img, calibration.bz, magnify, BZ_RGB, period=8, slope=1)
    _outline(img, calibration.bz, magnify, BZ_RGB)
    if percept is not None and percept.blobs:
        if ids is None:
            from patchsort.camera.sensor import blob_ids

            ids = blob_ids(labels[None], calibration)[0]
        _hatch(img, ids > 0, magnify, (30, 30, 30), period=6, slope=-1)
    pil = Image.fromarray(img)
    draw = ImageDraw.Draw(pil)
    if percept is not None:
        _annotate(draw, percept, ids, magnify)
    if target is not None:
        row, col = (target.row, target.col) if isinstance(target, Blob) else target
        cx, cy, r = (col + 0.5) * magnify, (row + 0.5) * magnify, 4 * magnify
        draw.ellipse((cx - r, cy - r, cx + r, cy + r), outline=(255, 0, 255), width=2)
    return np.asarray(pil)


def _annotate(draw: ImageDraw.ImageDraw, percept: Percept, ids: np.ndarray | None,
              magnify: int) -> None:
    font = ImageFont.load_default()
    for k, blob in enumerate(percept.blobs, start=1):
        bottom = blob.row
        if ids is not None:
            rows = np.flatnonzero((ids == k).any(axis=1))
            bottom = float(rows.max()) if rows.size else blob.row
        x, y = (blob.col + 0.5) * magnify, (bottom + 1.2) * magnify
        text = f"{blob.area:.0f}"
        box = draw.textbbox((x, y), text, font=font, anchor="mt")
        draw.rectangle(box, fill=(255, 255, 255))
        draw.text((x, y), text, fill=(0, 0, 0), font=font, anchor="mt")
        if blob.near_robot:  # dropped by colour-seek: crossed out
            cx, cy, r = (blob.col + 0.5) * magnify, (blob.row + 0.5) * magnify, 2 * magnify
            draw.line((cx - r, cy - r, cx + r, cy + r), fill=(255, 0, 0), width=2)
            draw.line((cx - r, cy + r, cx + r, cy - r), fill=(255, 0, 0), width=2)
