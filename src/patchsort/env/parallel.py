"""patchsort as a PettingZoo environment: every robot an agent that sees its fisheye camera.

>>> from patchsort.env import parallel_env
>>> env = parallel_env(robots=2, max_cycles=3)
>>> obs, infos = env.reset(seed=7)
>>> sorted(obs), env.observation_space("robot_0").shape
(['robot_0', 'robot_1'], (35,))
>>> while env.agents:
...     obs, rewards, terms, truncs, infos = env.step(
...         {a: env.action_space(a).sample() for a in env.agents})
>>> truncs
{'robot_0': True, 'robot_1': True}

Agents are ``robot_0 .. robot_{N-1}``; an action is ``Box(-1, 1, (2,), float32)``: forward
and turn, the command the behaviours give. Nothing terminates; every agent is truncated
after ``max_cycles`` steps (default ``experiment.steps``). ``info[agent]`` holds the exact
``Percept`` of the observation (``"percept"``) and the step it was sensed at (``"step"``).
Keyword arguments: ``patchsort.env.options``.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import AECEnv, ParallelEnv
from pettingzoo.utils import conversions

from patchsort.env.core import ACTION_SPACE_ARGS, Core, command, next_trial_seed
from patchsort.env.display import Rendering
from patchsort.env.options import RENDER_MODES, resolve


class PatchSortParallelEnv(Rendering, ParallelEnv):
    """All robots of one trial as PettingZoo agents stepping together.

    Args:
        **kwargs: see ``patchsort.env.options.resolve``.
    """

    metadata = {"name": "patchsort_v0", "render_modes": list(RENDER_MODES), "render_fps": 30,
                "is_parallelizable": True}

    def __init__(self, **kwargs: Any) -> None:
        opts = resolve(**kwargs)
        self.core = Core(opts)
        self.render_mode = opts.render_mode
        #: steps after which every agent is truncated (may be changed before a reset)
        self.max_cycles = opts.max_cycles
        self.possible_agents = [f"robot_{i}" for i in range(self.core.n)]
        self.agents: list[str] = []
        # one space object per agent, kept for the env's life (PettingZoo seeds them)
        self._obs_spaces = {a: copy.deepcopy(self.core.observer.space)
                            for a in self.possible_agents}
        self._action_spaces = {a: spaces.Box(**ACTION_SPACE_ARGS) for a in self.possible_agents}
        self._seeds: np.random.Generator | None = None
        #: the trial seed of the current episode
        self.trial_seed: int | None = None

    def observation_space(self, agent: str) -> spaces.Space:
        return self._obs_spaces[agent]

    def action_space(self, agent: str) -> spaces.Space:
        return self._action_spaces[agent]

    @property
    def state_space(self) -> spaces.Box:
        return self.core.state_space

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]:
        """Start trial ``seed`` (placement and every robot's stream as
        ``Simulation(config, seed)``); no seed: the next seed of this env's stream.
        ``options`` are accepted and unused."""
        self.trial_seed, self._seeds = next_trial_seed(seed, self._seeds)
        self.core.start(self.trial_seed)
        self.agents = list(self.possible_agents)
        out = self._observe()
        self._show()
        return out

    def step(self, actions: dict[str, Any]) -> tuple[dict[str, Any], dict[str, float],
                                                     dict[str, bool], dict[str, bool],
                                                     dict[str, dict[str, Any]]]:
        """One control step of every robot with its agent's action."""
        if not self.agents:
            raise RuntimeError("step() after every agent was truncated: call reset()")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"actions: no action for {', '.join(missing)}")
        rewards = self.core.advance([command(actions[a]) for a in self.possible_agents])
        obs, infos = self._observe()
        done = self.core.steps >= self.max_cycles
        names = self.agents
        if done:
            self.agents = []
        self._show()
        return (obs, dict(zip(names, rewards, strict=True)), dict.fromkeys(names, False),
                dict.fromkeys(names, done), infos)

    def _observe(self) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]:
        core = self.core
        obs = {a: core.observation(i) for i, a in enumerate(self.possible_agents)}
        infos = {a: core.info(i) for i, a in enumerate(self.possible_agents)}
        return obs, infos

    def state(self) -> Any:
        """The global top view of the table, (H, W, 3) uint8 (``state_space``)."""
        return self.core.state()


def parallel_env(**kwargs: Any) -> PatchSortParallelEnv:
    """The PettingZoo ``ParallelEnv`` (keyword arguments: ``patchsort.env.options``)."""
    return PatchSortParallelEnv(**kwargs)


def env(**kwargs: Any) -> AECEnv:
    """The AEC form: agents act in turn and the world steps once all have (PettingZoo's
    ``parallel_to_aec``, order enforced)."""
    return conversions.parallel_to_aec(parallel_env(**kwargs))
