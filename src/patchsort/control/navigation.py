"""VFH+ steering for the code's state-machine controllers, over the percept's local map.

The controllers ask three things of the robot's local map (``Percept.local_map``, which
vision builds because these controllers set ``needs_local_map``): the VFH+ direction for a
desired turn (``VFHPlus.computeTurnAngle``), which half is freer of walls and robots
(``LocalMap.getFreeerSide``), and the command that follows (``MovementUtils.applyVFH``).
Each controller keeps one ``VFHPlus`` (its hysteresis and last choice), as the code's do.
"""

from __future__ import annotations

from patchsort.config import Config
from patchsort.control.base import Command
from patchsort.control.vfh import VFHParams, VFHPlus, steer_to
from patchsort.localmap import LocalMap, puck_code
from patchsort.percept import Percept


class Navigator:
    """One robot's obstacle avoidance over its local map."""

    def __init__(self, config: Config) -> None:
        self.vfh = VFHPlus(VFHParams.from_config(config))

    @staticmethod
    def local_map(percept: Percept, ignore_colour: int | None = None) -> LocalMap:
        """The frame's map, with pucks of ``ignore_colour`` cleared (``postFilterOccupancy``)."""
        m = percept.local_map
        if m is None:
            raise ValueError("these controllers steer on Percept.local_map; set "
                             "needs_local_map so that vision builds it")
        return m if ignore_colour is None else m.without(puck_code(ignore_colour))

    def heading(self, percept: Percept, desired: float, ignore_pucks: bool = False,
                ignore_colour: int | None = None) -> float | None:
        """The VFH+ direction for ``desired`` (rad, + left), None if none is free."""
        return self.vfh.compute_turn_angle(self.local_map(percept, ignore_colour), desired,
                                           ignore_pucks)

    def freer_side(self, percept: Percept) -> int:
        """+1 when the left half holds no more walls and robots than the right, else -1."""
        return self.local_map(percept).freer_side()

    def steer(self, percept: Percept, desired: float, ignore_pucks: bool = False,
              ignore_colour: int | None = None) -> Command:
        """``MovementUtils.applyVFH``; ``ignore_colour``: pucks of this colour are not
        obstacles (HOMING clears the carried colour so the cache is not avoided)."""
        m = self.local_map(percept, ignore_colour)
        return steer_to(self.vfh.compute_turn_angle(m, desired, ignore_pucks), m.freer_side())
