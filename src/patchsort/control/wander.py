"""``wander``: a baseline that needs no camera: straight ahead, random turns at random times."""

from __future__ import annotations

import numpy as np

from patchsort.config import Config
from patchsort.control.base import Command, Controller
from patchsort.percept import Percept


class Wander(Controller):
    """Drive straight; with probability ``turn_probability`` per step start a turn of a random
    direction lasting 1..``turn_max_steps`` steps. All draws come from the robot's generator."""

    needs_percept = False

    def __init__(self, config: Config, rng: np.random.Generator) -> None:
        self.params = config.controller.wander
        self.rng = rng
        self._turn_left = 0
        self._turn = 0.0
        self._behaviour = "straight"

    @property
    def behaviour(self) -> str:
        return self._behaviour

    def act(self, percept: Percept | None) -> Command:
        if self._turn_left == 0 and self.rng.random() < self.params.turn_probability:
            self._turn_left = int(self.rng.integers(1, self.params.turn_max_steps + 1))
            self._turn = 1.0 if self.rng.random() < 0.5 else -1.0
        if self._turn_left > 0:
            self._turn_left -= 1
            self._behaviour = "turn"
            return (0.0, self._turn)
        self._behaviour = "straight"
        return (1.0, 0.0)

