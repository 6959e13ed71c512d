"""Label codes: what a camera pixel shows and what a local-map cell holds (one set of codes).

A label image stands for a perfect colour segmentation of the robot's camera image
(SPEC 2): every pixel is floor, wall, another robot, masked, or a puck of one colour. A
local map (``patchsort.localmap``) is built from label images, and each of its cells holds
the label of the pixel that wrote it, so both use these very codes: the renderer, the
sensor, the map kernel, the drawings and the controllers agree on them, and no two
constants of the same name mean different things.

This module sits on the ground floor (no camera import) because the local map, which the
controllers read, needs the codes and controllers never import the camera.
"""

from __future__ import annotations

FLOOR = 0
WALL = 1
ROBOT = 2
MASKED = 3  #: not imaged (outside the lens's circle, own hull or gripper); writes no map cell
PUCK0 = 4  #: label of puck colour k is PUCK0 + k


def puck_label(colour: int) -> int:
    """Label code of puck colour ``colour`` (index into the config's colours)."""
    return PUCK0 + int(colour)


#: the renderer's own code, never in a label image it hands out: a pixel showing the white
#: part of a puck whose colour is only a disc on its top (``pucks.colour_diameter``): drawn
#: depth-tested like a puck, so it hides what lies behind it, then written as FLOOR once
#: the frame is drawn, as white reads on a photo (``render.render_frames``)
PUCK_WHITE = 252

#: surface codes of a picture (``camera.look``): never in a label image, which the trials
#: read, but in the *surface image* the photo-like pictures are coloured from, where a
#: photo shows more than the label says (a puck's white side, the own gripper's body)
OUTSIDE = 253  #: a MASKED pixel outside the lens's image circle
OWN_BODY = 254  #: a MASKED pixel the own hull or gripper hides
PUCK_SIDE = 255  #: a puck's white surface: the side of a puck whose top has the label's
#: colour; with ``pucks.colour_diameter``, any of a puck's white part (a FLOOR pixel)
