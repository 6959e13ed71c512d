"""The scripted controllers as policies: ``ControllerPolicy("seeker")`` drives env agents.

>>> from patchsort.env import ControllerPolicy, parallel_env
>>> env = parallel_env(robots=2, controller="seeker", max_cycles=5)
>>> obs, infos = env.reset(seed=3)
>>> policy = ControllerPolicy("seeker").reset(env)
>>> while env.agents:
...     obs, rewards, terms, truncs, infos = env.step(policy.actions(obs, infos))

Driving every agent of ``parallel_env`` so gives exactly the trial of ``patchsort run``
with the same seed, bit for bit. How that is exact:

- the policy acts on the ``Percept`` in ``info["percept"]``, the one the env built the
  observation from, not on the float32 vector (which keeps only k blobs, rounded);
- each agent's controller is built the way ``Simulation`` builds its own, from the config
  with ``controller.name = name``, the facts the camera derives for it
  (``controller_facts``: tau_match, the lone-puck areas) and the robot's random stream of
  the trial seed;
- the action is a float64 array, which the env takes at that precision;
- a controller replaying a blind cycle ignores the percept it is given, and rendering its
  frame changes nothing (rendering is pure).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from patchsort.config import Config
from patchsort.control.base import Controller, wants_local_map
from patchsort.control.registry import make_controller
from patchsort.simulation import controller_facts, trial_generators


class ControllerPolicy:
    """One controller per agent, of the registered controller ``name``.

    Args:
        name: a registered controller (``patchsort.control``), e.g. "seeker", "proximal".
    """

    def __init__(self, name: str) -> None:
        self.name = name
        self.controllers: dict[str, Controller] = {}

    def start(self, config: Config, seed: int, agents: list[str]) -> ControllerPolicy:
        """New controllers for trial ``seed`` of ``config``, one per agent in robot order."""
        # built as Simulation builds its own: the camera's facts, the robot's stream
        cfg = config.with_overrides({"controller.name": self.name})
        facts = controller_facts(cfg)
        _, _, streams = trial_generators(seed, cfg.robots.count)
        self.controllers = {a: make_controller(cfg, streams[i], facts)
                            for i, a in enumerate(agents)}
        return self

    def reset(self, env: Any) -> ControllerPolicy:
        """Follow the episode ``env`` was just reset to (a patchsort env or a wrapper)."""
        base = env.unwrapped
        agents = list(getattr(base, "possible_agents", ["robot_0"]))
        return self.start(base.config, base.trial_seed, agents)

    def act(self, agent: str, info: Mapping[str, Any]) -> np.ndarray:
        """The action of ``agent`` from its step's info (``info["percept"]``)."""
        controller, percept = self.controllers[agent], info["percept"]
        if wants_local_map(controller) and percept.local_map is None:
            # the env's sensor makes local maps only when its own controllers read them
            raise ValueError(f"ControllerPolicy({self.name!r}) reads local maps: build the "
                             f"env with controller={self.name!r}")
        forward, turn = controller.act(percept)
        return np.array([forward, turn], dtype=np.float64)

    def actions(self, observations: Mapping[str, Any], infos: Mapping[str, Mapping[str, Any]]
                ) -> dict[str, np.ndarray]:
        """Actions of every agent that has an observation (a parallel env's step)."""
        return {a: self.act(a, infos[a]) for a in observations}

    def behaviours(self) -> dict[str, str]:
        """The behaviour in control of each agent's controller after its last action."""
        return {a: c.behaviour for a, c in self.controllers.items()}
