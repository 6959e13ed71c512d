"""TEMPORARY: the sense / decide / advance phases over today's ``Simulation`` internals.

Branch ``phases`` makes these public methods of ``Simulation``; this adapter lets the
environment be written against that API meanwhile and goes away at the merge.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from patchsort.control.base import wants_percept
from patchsort.percept import Percept
from patchsort.simulation import Simulation


@dataclass(frozen=True)
class Sensed:
    step: int
    percepts: list[Percept | None]
    labels: np.ndarray | None


class PhasedSimulation(Simulation):
    def wanted(self) -> list[int]:
        return [i for i, c in enumerate(self.controllers) if wants_percept(c)]

    def sense(self, which: Sequence[int] | None = None, *, labels: bool = False) -> Sensed:
        n = len(self.controllers)
        robots = list(range(n)) if which is None else list(which)
        out: list[Percept | None] = [None] * n
        if robots:
            for i, p in zip(robots, self.sensor.sense(self.state(), robots), strict=True):
                out[i] = p
        images = np.array(self.sensor.labels) if labels and robots else None
        return Sensed(self.steps_done, out, images)

    def decide(self, sensed: Sensed) -> list[tuple[float, float]]:
        return [c.act(p) for c, p in zip(self.controllers, sensed.percepts, strict=True)]

    def advance(self, commands: Sequence[tuple[float, float]]) -> None:
        self.world.set_drive(list(commands))
        for _ in range(self.config.physics.substeps):
            self.world.step()
        self.steps_done += 1
        self._state = None
        self._percepts = None
        if self.steps_done % self.config.metrics.log_every == 0:
            self._log_now()
        for obs in self.observers:
            obs(self)
