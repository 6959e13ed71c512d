"""The robot's perception of one picture, for people (``patchsort perceive``).

Two panels side by side over a status line: on the left the picture itself with the
backup zone BZ and the two avoidance zones outlined, each blob outlined with its ground area
(cm^2) and colour-seek's target ringed; on the right the label image the segmentation
made of it, drawn as every camera view is (``draw.camera``); below, the carried colour,
the behaviour the controller would choose and the target. A pure function of arrays.
"""

from __future__ import annotations

import numpy as np
from PIL import Image, ImageDraw, ImageFont
from scipy.ndimage import binary_fill_holes

from patchsort.camera.calibration import Calibration
from patchsort.draw.camera import BZ_RGB, ZONE_TINT, _outline, draw_camera
from patchsort.percept import Blob, Percept

BZ_LINE = BZ_RGB
ROBOT_ZONE_LINE = ZONE_TINT["right"][0]
WALL_ZONE_LINE = ZONE_TINT["left"][1]
BLOB_LINE = (0, 0, 0)
TARGET_RING = (255, 0, 255)
STATUS_HEIGHT = 16


def draw_perception(rgb: np.ndarray, labels: np.ndarray, calibration: Calibration,
                    percept: Percept, ids: np.ndarray, *, behaviour: str,
                    target: Blob | None, magnify: int = 4) -> np.ndarray:
    """RGB picture (H*magnify + status, 2*W*magnify, 3) of a picture and its percept.

    Args:
        rgb: (H, W, 3) uint8 picture the percept was made from.
        labels: (H, W) its label image.
        calibration: the camera's tables (zones, BZ, colour names).
        percept: the percept of ``labels``.
        ids: (H, W) blob numbers of the pixels (``sensor.blob_ids``).
        behaviour: the behaviour the controller chose on the percept.
        target: the blob colour-seek would steer to, if any.
        magnify: pixel size in the picture.
    """
    cal, m = calibration, magnify
    photo = np.repeat(np.repeat(rgb, m, axis=0), m, axis=1).copy()
    # the zones leave out the pixels without floor (the own gripper): outline them whole
    _outline(photo, binary_fill_holes(cal.robot_zone), m, ROBOT_ZONE_LINE)
    _outline(photo, binary_fill_holes(cal.wall_zone), m, WALL_ZONE_LINE)
    _outline(photo, cal.bz, m, BZ_LINE)
    for k in range(1, len(percept.blobs) + 1):
        _outline(photo, ids == k, m, BLOB_LINE)
    right = draw_camera(labels, cal, percept, magnify=m, target=target, ids=ids)
    h, w = photo.shape[:2]
    canvas = Image.new("RGB", (2 * w, h + STATUS_HEIGHT), (255, 255, 255))
    canvas.paste(Image.fromarray(photo), (0, 0))
    canvas.paste(Image.fromarray(right), (w, 0))
    draw = ImageDraw.Draw(canvas)
    font = ImageFont.load_default()
    for blob in percept.blobs:
        x, y = (blob.col + 0.5) * m, (blob.row + 0.5) * m
        box = draw.textbbox((x + 2 * m, y - 2 * m), f"{blob.area:.0f}", font=font)
        draw.rectangle(box, fill=(255, 255, 255))
        draw.text((x + 2 * m, y - 2 * m), f"{blob.area:.0f}", fill=BLOB_LINE, font=font)
    if target is not None:
        cx, cy, r = (target.col + 0.5) * m, (target.row + 0.5) * m, 4 * m
        draw.ellipse((cx - r, cy - r, cx + r, cy + r), outline=TARGET_RING, width=2)
    draw.text((4, h + 2), status_line(percept, cal.colours, behaviour, target),
              fill=(0, 0, 0), font=font)
    return np.asarray(canvas)


def status_line(percept: Percept, colours: tuple[str, ...], behaviour: str,
                target: Blob | None) -> str:
    """One line: carried colour, chosen behaviour, colour-seek's target."""
    carried = "nothing" if percept.carrying is None else colours[percept.carrying]
    aim = "none" if target is None else (
        f"{colours[target.colour]} blob, {target.area:.0f} cm^2 at "
        f"{np.degrees(target.bearing):+.0f} deg")
    return f"carrying {carried} | behaviour {behaviour} | colour-seek target {aim}"
