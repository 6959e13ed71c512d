"""What a simulation needs of its physics: the ``World`` protocol.

``Simulation`` drives the world through these four members only, so another engine (or a
replay of recorded states) can stand in for ``PhysicsWorld`` without touching the tick:
commands go in through ``set_drive``, time passes in ``step``, and everything downstream
(cameras, metrics, outputs) reads the plain arrays of ``snapshot``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from patchsort.world.bodies import RobotGeometry
from patchsort.world.state import WorldState


@runtime_checkable
class World(Protocol):
    """The physics behind a trial, seen from the simulation."""

    @property
    def geometry(self) -> RobotGeometry:
        """The robots' outline and gripper (what ``held_pucks`` and the views measure by)."""
        ...

    def set_drive(self, commands: np.ndarray | Sequence[tuple[float, float]]) -> None:
        """Drive commands (N, 2), forward and turn in [-1, 1], held until changed."""
        ...

    def step(self) -> None:
        """One physics step (``physics.dt``) under the current drive commands."""
        ...

    def snapshot(self, step: int) -> WorldState:
        """The world now as fresh arrays, stamped with the control step ``step``."""
        ...
