"""VFH+ steering for the code's state-machine controllers (``MovementUtils.applyVFH``).

The controllers ask three things of the robot's local map: the VFH+ direction for a desired
turn (``VFHPlus.computeTurnAngle``), which image half is freer of walls and robots
(``LocalMap.getFreeerSide``), and the command that follows (``MovementUtils.applyVFH``:
no free direction, half speed turning to the freer side; else full speed toward the VFH+
angle, scaled by pi / 2 as the code does).

PLACEHOLDER until the ``localmap`` branch lands: ``heading`` and ``freer_side`` read the
percept's avoidance-zone counts, not a VFH+ histogram.
"""

from __future__ import annotations

import math

from patchsort.config import Config
from patchsort.control.base import Command
from patchsort.control.movement import movement_command
from patchsort.percept import Percept


class Navigator:
    """One robot's obstacle avoidance over its local map."""

    def __init__(self, config: Config) -> None:
        self.config = config

    def heading(self, percept: Percept, desired: float, ignore_pucks: bool = False,
                ignore_colour: int | None = None) -> float | None:
        """The VFH+ direction nearest ``desired`` (rad, robot frame), None if none is free."""
        left = percept.wall_left + percept.robot_left
        right = percept.wall_right + percept.robot_right
        if left == 0 and right == 0:
            return max(-math.pi / 2, min(math.pi / 2, desired))
        if left > 0 and right > 0:
            return None
        return math.pi / 3 if right > 0 else -math.pi / 3

    def freer_side(self, percept: Percept) -> int:
        """+1 when the left half holds no more walls and robots than the right, else -1."""
        left = percept.wall_left + percept.robot_left
        right = percept.wall_right + percept.robot_right
        return 1 if left <= right else -1

    def steer(self, percept: Percept, desired: float, ignore_pucks: bool = False,
              ignore_colour: int | None = None) -> Command:
        """``MovementUtils.applyVFH``; ``ignore_colour``: pucks of this colour are not
        obstacles (HOMING's ``postFilterOccupancy`` of the carried colour)."""
        angle = self.heading(percept, desired, ignore_pucks, ignore_colour)
        if angle is None:
            return movement_command(0.5, 0.5 * math.pi * self.freer_side(percept))
        return movement_command(1.0, 0.5 * math.pi * angle)
