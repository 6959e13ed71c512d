"""Label codes of the camera's label images (one place, so renderer, vision and drawings agree).

A label image stands for a perfect colour segmentation of the robot's camera image
(SPEC 2): every pixel is floor, wall, another robot, masked, or a puck of one colour.
"""

from __future__ import annotations

FLOOR = 0
WALL = 1
ROBOT = 2
MASKED = 3
PUCK0 = 4  #: label of puck colour k is PUCK0 + k


def puck_label(colour: int) -> int:
    """Label code of puck colour ``colour`` (index into the config's colours)."""
    return PUCK0 + int(colour)
