"""What a robot's vision hands to its controller: a small, camera-independent summary.

A controller sees only a ``Percept``, never the world, so a controller written against it
could drive a real robot whose camera pipeline produced the same summary.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, is_dataclass
from typing import NamedTuple

import numpy as np

from patchsort.localmap import LocalMap


def _same(a: object, b: object) -> bool:
    """Equal values, NaN equal to NaN (a blob without a ground point has a NaN bearing);
    arrays, tuples and dataclasses (a local map) compared element by element."""
    if a is b:
        return True
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return (isinstance(a, np.ndarray) and isinstance(b, np.ndarray)
                and np.array_equal(a, b, equal_nan=a.dtype.kind in "fc"))
    if isinstance(a, tuple) and isinstance(b, tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if is_dataclass(a) and type(a) is type(b) and not isinstance(a, type):
        return all(_same(getattr(a, f.name), getattr(b, f.name)) for f in fields(a))
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return bool(a == b)


class Blob(NamedTuple):
    """One 8-connected component of one puck colour in the label image.

    A named tuple rather than a dataclass: a frame may hold a hundred blobs, and a tuple is
    built in one call from a row of the blob table (``camera.sensor``), a fifth of the
    cost of a frozen dataclass's ``__init__``. Fields are read by name, as before.

    Attributes:
        colour: colour code (index into the config's colours).
        pixels: number of pixels.
        area: sum of the pixels' ground areas, cm^2 (the paper's blob size).
        row, col: centre pixel (mean row and column of the blob's pixels).
        bearing: atan2(y, x) of the centre pixel's ground point in the robot frame, rad
            (positive = left).
        distance: distance of that ground point from the camera, cm.
        near_robot: some pixel lies within ``robot_filter_px`` of a ROBOT pixel.
        touches_gripper: some pixel lies in the rows where the robot's own gripper pocket
            is imaged (an unladen robot's blobs only: a laden one's stop above them).
    """

    colour: int
    pixels: int
    area: float
    row: float
    col: float
    bearing: float
    distance: float
    near_robot: bool
    touches_gripper: bool

    # Value equality with NaN equal to NaN, so two renders of one frame compare equal
    # (the environment's seed checks compare the percepts it hands out in ``info``); only
    # with another Blob, never with a plain tuple of the same values.
    def __eq__(self, other: object) -> bool:
        if other.__class__ is not self.__class__:
            return NotImplemented
        return all(_same(a, b) for a, b in zip(self, other, strict=True))  # type: ignore[call-overload]

    def __ne__(self, other: object) -> bool:
        eq = self.__eq__(other)
        return eq if eq is NotImplemented else not eq

    def __hash__(self) -> int:
        return hash(tuple(None if isinstance(v, float) and math.isnan(v) else v for v in self))


@dataclass(frozen=True)
class Percept:
    """Everything the paper's behaviours read from one camera frame.

    Attributes:
        bz: (n_colours,) proportion of backup-zone pixels showing each puck colour.
        wall_left, wall_right: WALL pixels inside the wall avoidance zone, per image half.
        robot_left, robot_right: ROBOT pixels inside the robot avoidance zone, per half.
        robot_fraction: p_r, the fraction of active (unmasked) pixels labelled ROBOT.
        carrying: colour code seen at the gripper centre, or None.
        blobs: the puck blobs of the frame.
        local_map: the frame's obstacle grid (``patchsort.localmap``), built only when a
            controller asks for it (``needs_local_map``); None otherwise.
    """

    bz: np.ndarray
    wall_left: int = 0
    wall_right: int = 0
    robot_left: int = 0
    robot_right: int = 0
    robot_fraction: float = 0.0
    carrying: int | None = None
    blobs: tuple[Blob, ...] = field(default_factory=tuple)
    local_map: LocalMap | None = None

    # Value equality (the generated one compares ``bz`` arrays and raises); unhashable, as
    # it holds arrays.
    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Percept):
            return NotImplemented
        return all(_same(getattr(self, f.name), getattr(other, f.name)) for f in fields(self))

    __hash__ = None  # type: ignore[assignment]


@dataclass(frozen=True, slots=True)
class SensorFacts:
    """What a robot's camera tells its controller once, before the trial: facts of the
    camera model (its calibration), not of any frame.

    The simulation derives them once per camera config (``camera.facts``) and hands them to
    the controllers it builds, so a controller reads them without importing the camera and
    the config stays what the user wrote. A fact is None when it was not derived: the
    config sets the value itself (which then wins), or the controller never reads it.

    Attributes:
        tau_match: colour_back_up's deposit threshold by the paper's rule: one puck wholly
            inside BZ exceeds it (``camera.thresholds``).
        tau_no_match: the turning threshold, 2 * tau_match capped at 1: two pucks wholly
            inside BZ exceed it, one does not.
        puck_area_by_range: the ground area of a lone puck's blob at 8, 9, ..., 40 cm from
            the camera, cm^2 (``camera.puck_area``): how the code's baselines count the
            pucks of a blob.
        hysteresis_px: colour-seek's target shift limit in this camera's pixels (the
            config's value is in the paper camera's pixels, an angle: ``camera.zones``).
    """

    tau_match: float | None = None
    tau_no_match: float | None = None
    puck_area_by_range: tuple[float, ...] | None = None
    hysteresis_px: float | None = None


#: no facts derived: what a controller built without a simulation gets (its config must then
#: set what it reads, e.g. ``controller.colour_back_up.tau_match``)
NO_FACTS = SensorFacts()
