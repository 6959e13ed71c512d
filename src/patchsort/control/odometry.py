"""Dead reckoning: a robot's pose from the commands it gave, for Cache Consensus.

Cache Consensus keeps cache points on the floor, so it needs the robot's pose. The code
reads ``SimAPS``, the simulator's true pose of the body (on the real robots an overhead
localisation system). Ours integrates the robot's own drive commands at their settled
speeds: robot-side and camera-free, but it drifts whenever the robot pushes against a wall
or another robot, or a puck slows it. How far (``python studies/cluster_sizes.py --steps
1000``, cachecons, 3 robots, seed 0): 30 cm and 34 degrees after 100 steps, 73 cm after
500, 108 cm after 1,000 (means of 3 robots); a lone robot on an empty table drifts about
5 cm and 10 degrees in 150 steps (the drive's lag of about a third of a step). Far from the
code's true pose: cache points drift with it, and are renewed only when a larger cluster is
seen.
"""

from __future__ import annotations

import math

from patchsort.config import Config
from patchsort.control.base import Command


class Odometry:
    """The pose (x, y, heading) of the robot's centre in the frame it started in, from the
    commands it gave at their settled speeds (``robots.max_speed``, ``robots.max_turn_rate``
    over one control step)."""

    def __init__(self, config: Config) -> None:
        step = config.physics.substeps * config.physics.dt
        self._ds = config.robots.max_speed * step
        self._dtheta = config.robots.max_turn_rate * step
        self.x = 0.0
        self.y = 0.0
        self.heading = 0.0

    def advance(self, command: Command) -> None:
        """Move the estimate by one control step of ``command`` (midpoint heading)."""
        forward, turn = command
        dtheta = turn * self._dtheta
        mid = self.heading + 0.5 * dtheta
        self.x += forward * self._ds * math.cos(mid)
        self.y += forward * self._ds * math.sin(mid)
        self.heading = math.remainder(self.heading + dtheta, math.tau)

    def to_world(self, x: float, y: float) -> tuple[float, float]:
        """A point of the robot's frame (x forward, y left of its centre) in the odometry
        frame."""
        c, s = math.cos(self.heading), math.sin(self.heading)
        return (self.x + c * x - s * y, self.y + s * x + c * y)

    def to_robot(self, x: float, y: float) -> tuple[float, float]:
        """A point of the odometry frame in the robot's frame."""
        dx, dy = x - self.x, y - self.y
        c, s = math.cos(self.heading), math.sin(self.heading)
        return (c * dx + s * dy, -s * dx + c * dy)
