"""Shapes of the bodies in their own frames: pure geometry shared by physics and cameras.

Robot frame: x forward, y to the left, origin at the hull centre. The SRV-1 hull is a box;
the passive scoop is a U on the front made of two arms, the hull's front face closing it.
"""

from __future__ import annotations

from dataclasses import dataclass

from patchsort.config import Config

Box = tuple[float, float, float, float]  # x_min, y_min, x_max, y_max in the robot frame


@dataclass(frozen=True)
class RobotGeometry:
    """Hull and scoop of one robot, derived from the robot config."""

    length: float
    width: float
    height: float
    scoop_opening: float
    scoop_depth: float
    scoop_thickness: float
    camera_height: float

    @classmethod
    def from_config(cls, config: Config) -> RobotGeometry:
        r = config.robots
        return cls(r.length, r.width, r.height, r.scoop_opening, r.scoop_depth,
                   r.scoop_thickness, config.camera.mount_height)

    @property
    def front(self) -> float:
        """x of the hull's front face (where the camera sits)."""
        return self.length / 2.0

    @property
    def hull(self) -> Box:
        return (-self.length / 2, -self.width / 2, self.length / 2, self.width / 2)

    @property
    def scoop_arms(self) -> tuple[Box, Box]:
        """Left and right arm of the U scoop."""
        x0, x1 = self.front, self.front + self.scoop_depth
        y0 = self.scoop_opening / 2
        y1 = y0 + self.scoop_thickness
        return ((x0, y0, x1, y1), (x0, -y1, x1, -y0))

    @property
    def scoop_height(self) -> float:
        """Height of the scoop arms: low, so pucks (0.6) are caught and cameras see over."""
        return 2.0

    @property
    def extent(self) -> float:
        """Largest distance of any body point from the centre (for placement and culling)."""
        x = self.front + self.scoop_depth
        y = self.scoop_opening / 2 + self.scoop_thickness
        return max((x * x + y * y) ** 0.5, ((self.length / 2) ** 2 + (self.width / 2) ** 2) ** 0.5)

    def holds(self, x_local: float, y_local: float) -> bool:
        """Whether a puck centred at this robot-frame point sits in the scoop."""
        return (self.front <= x_local <= self.front + self.scoop_depth
                and abs(y_local) <= self.scoop_opening / 2)
