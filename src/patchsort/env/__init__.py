"""patchsort as a reinforcement-learning environment (needs the ``rl`` extra).

- ``parallel_env(**kwargs)``: the PettingZoo ``ParallelEnv``, one agent per robot;
- ``env(**kwargs)``: its AEC form;
- ``gymnasium.make("patchsort/PatchSort-v0", **kwargs)``: single-agent, the policy drives
  robot 0 and the others run a named controller (``others="seeker"``);
- ``ControllerPolicy("seeker")``: the scripted controllers as policies over the env.

Importing this module registers the Gymnasium id. Keyword arguments and the observation,
reward and render options: ``patchsort.env.options``, ``observations``, ``rewards``.
"""

from __future__ import annotations

from patchsort.env.parallel import PatchSortParallelEnv, env, parallel_env
from patchsort.env.policy import ControllerPolicy
from patchsort.env.single import ENV_ID, PatchSortEnv, register_envs

register_envs()

__all__ = ["ENV_ID", "ControllerPolicy", "PatchSortEnv", "PatchSortParallelEnv", "env",
           "parallel_env", "register_envs"]
