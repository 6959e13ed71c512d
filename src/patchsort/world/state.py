"""A snapshot of the world: plain arrays that cameras, metrics and writers read.

The snapshot is the only thing that leaves the physics module: everything downstream
(rendering, metrics, output files) is a pure function of it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class WorldState:
    """Positions in cm and headings in radians, the table centre at the origin.

    Attributes:
        step: control steps simulated so far.
        puck_xy: (P, 2) float64 puck centres.
        puck_colour: (P,) int64 colour index into ``colours``.
        robot_xy: (N, 2) float64 robot body centres.
        robot_heading: (N,) float64 headings, counter-clockwise from +x.
        colours: colour names, index = colour code.
    """

    step: int
    puck_xy: np.ndarray
    puck_colour: np.ndarray
    robot_xy: np.ndarray
    robot_heading: np.ndarray
    colours: tuple[str, ...]

    @property
    def n_pucks(self) -> int:
        return int(self.puck_xy.shape[0])

    @property
    def n_robots(self) -> int:
        return int(self.robot_xy.shape[0])
