"""Turn angles into drive commands, and dead reckoning of those commands.

The code's state-machine controllers ask for a movement as (forward speed, turn angle):
``MovementCommand`` (src/localmap/MovementCommand.java) scales the forward speed down as the
angle grows and saturates the torque, after Durham and Bullo's smooth nearness-diagram
navigation (``MovementUtils.getSpeedScale`` / ``getTorqueScale``). Our commands are the same
fractions of full speed and full turn rate, so the mapping carries over unchanged.

``Odometry`` integrates the commands a robot gave into a pose in its own frame: the
camera-free, robot-side estimate Cache Consensus needs for its cache points (the code reads
the simulator's true pose instead, ``SimAPS``).
"""

from __future__ import annotations

import math

from patchsort.config import Config
from patchsort.control.base import Command

QUARTER_TURN = math.pi / 4


def _sat(x: float, lo: float, hi: float) -> float:
    return lo if x <= lo else hi if x >= hi else x


def speed_scale(turn_angle: float) -> float:
    """Forward scale for a turn angle: 1 straight ahead, down to 0.25 from 45 degrees on
    (code: ``MovementUtils.getSpeedScale``; it never stops, which made VFH+ oscillate)."""
    return _sat((QUARTER_TURN - abs(turn_angle)) / QUARTER_TURN, 0.25, 1.0)


def torque_scale(turn_angle: float) -> float:
    """Turn command for a turn angle: 2 / (pi / 2) per radian, full from 45 degrees
    (code: ``MovementUtils.getTorqueScale``, K = 2)."""
    return _sat(2.0 * turn_angle / (0.5 * math.pi), -1.0, 1.0)


def movement_command(forward_speed: float, turn_angle: float) -> Command:
    """The code's ``MovementCommand(forwardSpeed, turnAngle)`` as our ``(forward, turn)``.

    Args:
        forward_speed: in [-1, 1], scaled by ``speed_scale(turn_angle)``.
        turn_angle: the angle to turn toward, rad (positive = left).
    """
    return (forward_speed * speed_scale(turn_angle), torque_scale(turn_angle))


class Odometry:
    """Dead reckoning: the pose (x, y, heading) of the robot's centre in the frame it
    started in, from the commands it gave at their settled speeds (``robots.max_speed``,
    ``robots.max_turn_rate`` over one control step). Pushes against walls and other robots
    make it drift; the drift is measured in ``benchmarks/odometry_drift.py``."""

    def __init__(self, config: Config) -> None:
        step = config.physics.substeps * config.physics.dt
        self._ds = config.robots.max_speed * step
        self._dtheta = config.robots.max_turn_rate * step
        self.x = 0.0
        self.y = 0.0
        self.heading = 0.0

    def advance(self, command: Command) -> None:
        """Move the estimate by one control step of ``command``."""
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
