"""Colours of pucks, robots and labels in every picture (one place, so all views agree).

Two views of a camera frame:

- the *colour view* (``label_palette``, ``colour_view``): one colour per label, floor white,
  wall black, robots blue, masked dark grey, each puck its colour all over. What
  ``patchsort perceive`` and ``fit-colours`` read back exactly by default, snapshot's
  ``view_<i>.png``, a filmed view for ``patchsort drive``, the perception picture's label
  panel;
- the *photo-like view* (``photo_palette`` over ``camera.look``'s surface image): what the
  SRV-1's photos show (docs/fidelity/segment.md): the cream table, its black rim, the
  pucks' coloured tops over white sides, other robots blue, the own gripper's blue body at
  the bottom of the image, black outside the image circle. The viewer's and videos' camera
  panel, snapshot's ``camera_<i>.png`` and ``photo_<i>.png`` and the environment's ``rgb``
  observation.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from matplotlib import colors as mcolors

from patchsort.labels import (
    FLOOR,
    MASKED,
    OUTSIDE,
    OWN_BODY,
    PUCK0,
    PUCK_SIDE,
    ROBOT,
    WALL,
)

if TYPE_CHECKING:
    from patchsort.camera.segment import ColourModel

RGB = tuple[int, int, int]

PUCK_RGB: dict[str, RGB] = {"red": (220, 40, 40), "green": (40, 170, 70), "pink": (235, 110, 200)}
FALLBACK: list[RGB] = [(230, 140, 20), (40, 120, 220), (140, 80, 40), (120, 60, 200),
                       (20, 160, 160)]
ROBOT_RGB: RGB = (50, 90, 220)
WALL_RGB: RGB = (0, 0, 0)
FLOOR_RGB: RGB = (255, 255, 255)
MASKED_RGB: RGB = (70, 70, 70)
TABLE_RGB: RGB = (245, 245, 240)
BACKGROUND_RGB: RGB = (60, 60, 60)

#: the photo-like view (``photo_palette``): the SRV-1 photos' colours, by eye
CREAM_RGB: RGB = (232, 222, 192)  # the table top
RIM_RGB: RGB = (25, 25, 25)  # the table's rim
PUCK_SIDE_RGB: RGB = (248, 248, 248)  # an air-hockey puck's side (its top is its colour)
GRIPPER_RGB: RGB = (30, 70, 190)  # the own gripper's body, as the real one, blue
ROOM_RGB: RGB = MASKED_RGB  # above the horizon: the room, which the world does not have
OUTSIDE_RGB: RGB = (0, 0, 0)  # outside the lens's image circle

#: tint of a robot by the behaviour in control (unknown names get the plain robot colour)
BEHAVIOUR_RGB: dict[str, RGB] = {
    "straight": (50, 90, 220),
    "escape": (230, 60, 30),
    "colour_back_up": (240, 180, 0),
    "steer_away": (140, 60, 200),
    "colour_seek": (0, 170, 170),
    "turn": (140, 60, 200),
    # the baselines' states (bhd, probseek, cachecons), by the paper's behaviour they play
    "forward": (50, 90, 220),
    "pu_scan": (50, 90, 220),
    "de_scan": (50, 90, 220),
    "pu_target": (0, 170, 170),
    "de_target": (0, 170, 170),
    "homing": (0, 170, 170),
    "push": (0, 120, 60),
    "de_push": (0, 120, 60),
    "backup": (240, 180, 0),
    "de_backup": (240, 180, 0),
    "de_turn": (140, 60, 200),
    "exile": (230, 60, 30),
    "spit_out": (230, 60, 30),
}


def puck_rgb(name: str, index: int) -> RGB:
    """RGB of a puck colour: the paper's three, any CSS/matplotlib colour name, else a palette."""
    if name in PUCK_RGB:
        return PUCK_RGB[name]
    if name in mcolors.CSS4_COLORS:
        r, g, b = mcolors.to_rgb(name)
        return (int(r * 255), int(g * 255), int(b * 255))
    return FALLBACK[index % len(FALLBACK)]


def label_palette(colours: Sequence[str]) -> np.ndarray:
    """(256, 3) uint8 RGB per label code: the SPEC's colour view of a label image (codes
    that name no label get the masked colour)."""
    pal = np.zeros((256, 3), dtype=np.uint8)
    pal[:] = MASKED_RGB
    pal[FLOOR], pal[WALL], pal[ROBOT] = FLOOR_RGB, WALL_RGB, ROBOT_RGB
    for k, name in enumerate(colours):
        pal[PUCK0 + k] = puck_rgb(name, k)
    return pal


def photo_palette(colours: Sequence[str]) -> np.ndarray:
    """(256, 3) uint8 RGB per surface code (``camera.look``): the photo-like view. The
    label codes as a photo shows them (floor cream, wall the rim's black, robots as in
    the colour view, the pucks' tops their colours), then a puck's side white, the own
    body the gripper's blue, outside the image circle black."""
    pal = label_palette(colours)
    pal[FLOOR], pal[WALL], pal[MASKED] = CREAM_RGB, RIM_RGB, ROOM_RGB
    pal[PUCK_SIDE], pal[OWN_BODY], pal[OUTSIDE] = PUCK_SIDE_RGB, GRIPPER_RGB, OUTSIDE_RGB
    return pal


def colour_view(labels: np.ndarray, palette: np.ndarray) -> np.ndarray:
    """Label images (..., H, W) in a palette's colours, (..., H, W, 3) uint8: the palette's
    rows taken by label code (``numpy.take``: the bytes of ``palette[labels]`` at a quarter
    of fancy indexing's cost, which the environment's rgb observation paid every step)."""
    return np.take(palette, labels, axis=0)


def palette_colour_model(colours: Sequence[str]) -> ColourModel:
    """The colour model of our own colour view (``label_palette``): one centroid per
    floor, wall, robot and puck colour at its palette colour, the tolerance half the
    smallest Delta E between two of them (no pixel is within it of two). What ``patchsort
    perceive`` reads a picture with when the config has no ``camera.colour_model``: it
    recovers the labels of a render's colour view exactly."""
    from patchsort.camera.segment import ColourModel, srgb_to_lab

    codes = np.array([FLOOR, WALL, ROBOT, *(PUCK0 + k for k in range(len(colours)))],
                     dtype=np.uint8)
    lab = srgb_to_lab(label_palette(colours)[codes])
    d = np.linalg.norm(lab[:, None] - lab[None], axis=-1)
    tol = float(d[~np.eye(len(codes), dtype=bool)].min()) / 2
    return ColourModel(codes, lab, tol, FLOOR)
