"""Shapes of the bodies in their own frames: pure geometry shared by physics and cameras.

Robot frame: x forward, y to the left, origin at the hull centre. The SRV-1 hull is a box
(the paper's 12.5 x 10.8). The gripper is the authors' (BOTSlab/PuckSwarm,
src/arena/Robot.java): a circular pocket, an arc of radius 3.6 from 65 to 295 degrees
(open at the front) centred 6.12 ahead of the camera, joined to the hull by two shoulder
wedges, plus a "bow" disc of the same circle that stops robots and walls but lets pucks in.
The camera sits on the centre line ``camera_setback`` (2.52) behind the hull's front edge,
as the code's body origin does; so the pocket's back touches the hull's front.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from patchsort.config import Config

Box = tuple[float, float, float, float]  # x_min, y_min, x_max, y_max in the robot frame
Point = tuple[float, float]


@dataclass(frozen=True)
class RobotGeometry:
    """Hull, camera and gripper of one robot, derived from the robot config."""

    length: float
    width: float
    height: float
    camera_setback: float
    gripper_radius: float
    gripper_offset: float
    gripper_mouth_deg: float
    gripper_height: float
    shoulder_inner: float
    camera_height: float
    arc_segments: int = 10

    @classmethod
    def from_config(cls, config: Config) -> RobotGeometry:
        r = config.robots
        return cls(r.length, r.width, r.height, r.camera_setback, r.gripper_radius,
                   r.gripper_offset, r.gripper_mouth_deg, r.gripper_height,
                   r.shoulder_inner, config.camera.mount_height)

    @property
    def front(self) -> float:
        """x of the hull's front edge."""
        return self.length / 2.0

    @property
    def camera_x(self) -> float:
        """x of the camera: ``camera_setback`` behind the hull's front edge."""
        return self.front - self.camera_setback

    @property
    def gripper_centre(self) -> float:
        """x of the pocket's centre (and of the bow disc)."""
        return self.camera_x + self.gripper_offset

    @property
    def hull(self) -> Box:
        return (-self.length / 2, -self.width / 2, self.length / 2, self.width / 2)

    def arc_points(self) -> list[Point]:
        """The pocket's arc as a polyline, from the left lip round the back to the right lip
        (the code's ``createArc``: ``arc_segments`` chords of the circle)."""
        a0 = math.radians(self.gripper_mouth_deg)
        a1 = 2.0 * math.pi - a0
        n = self.arc_segments
        cx, r = self.gripper_centre, self.gripper_radius
        return [(cx + r * math.cos(a0 + (a1 - a0) * k / n),
                 r * math.sin(a0 + (a1 - a0) * k / n)) for k in range(n + 1)]

    def lip(self) -> Point:
        """The left end of the arc (the right one is its mirror image)."""
        a0 = math.radians(self.gripper_mouth_deg)
        return (self.gripper_centre + self.gripper_radius * math.cos(a0),
                self.gripper_radius * math.sin(a0))

    def shoulders(self) -> tuple[list[Point], list[Point]]:
        """Left and right shoulder wedges joining the hull's front edge to the arc's lips
        (the code's, with the outer corner at the hull's side)."""
        lx, ly = self.lip()
        f, w = self.front, self.width / 2
        left = [(f, self.shoulder_inner), (lx, ly), (f, w)]
        right = [(f, -w), (lx, -ly), (f, -self.shoulder_inner)]
        return left, right

    @property
    def gripper_boxes(self) -> tuple[Box, Box]:
        """The gripper's two sides as boxes, for other robots' cameras (the hull's front
        closes the pocket's back; the held puck between them stays visible)."""
        lx, _ = self.lip()
        y0, y1 = self.lip()[1], self.gripper_radius + 0.3
        return ((self.front, y0, lx, y1), (self.front, -y1, lx, -y0))

    @property
    def overall_length(self) -> float:
        """From the hull's back to the bow's front."""
        return self.gripper_centre + self.gripper_radius + self.length / 2

    @property
    def extent(self) -> float:
        """Largest distance of any body point from the centre (for placement and culling)."""
        tip = self.gripper_centre + self.gripper_radius
        return max(tip, math.hypot(self.length / 2, self.width / 2))

    def holds(self, x_local: float, y_local: float) -> bool:
        """Whether a puck centred at this robot-frame point sits in the pocket (its centre
        inside the pocket's circle)."""
        return math.hypot(x_local - self.gripper_centre, y_local) <= self.gripper_radius
