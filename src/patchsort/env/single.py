"""patchsort as a single-agent Gymnasium environment: one learner among scripted robots.

>>> import gymnasium
>>> import patchsort.env  # registers the id
>>> env = gymnasium.make("patchsort/PatchSort-v0", robots=3, others="seeker", max_cycles=5)
>>> obs, info = env.reset(seed=1)
>>> obs.shape
(35,)

The policy drives robot 0; robots 1..N-1 run the controller ``others`` (default the
config's ``controller.name``) with their own random streams, exactly as in
``Simulation(config, seed)``, their frames rendered only when their controller reads them.
Observation, reward, render modes and ``max_cycles``: as ``patchsort.env.parallel``, for
robot 0.
"""

from __future__ import annotations

from typing import Any

import gymnasium
from gymnasium import spaces

from patchsort.env.core import ACTION_SPACE_ARGS, Core, command, next_trial_seed
from patchsort.env.display import Rendering
from patchsort.env.options import RENDER_MODES, resolve

ENV_ID = "patchsort/PatchSort-v0"


class PatchSortEnv(Rendering, gymnasium.Env):
    """Robot 0 of a trial as a Gymnasium agent; the others run a scripted controller.

    Args:
        others: the controller of robots 1..N-1 (``controller.name``).
        **kwargs: see ``patchsort.env.options.resolve``.
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 30}

    def __init__(self, others: str | None = None, **kwargs: Any) -> None:
        if others is not None:
            if kwargs.get("controller") not in (None, others):
                raise TypeError("give others= or controller=, not both")
            kwargs["controller"] = others
        opts = resolve(**kwargs)
        self.core = Core(opts, agents=1)
        self.render_mode = opts.render_mode
        self.max_cycles = opts.max_cycles
        self.observation_space = self.core.observer.space
        self.action_space = spaces.Box(**ACTION_SPACE_ARGS)
        self.trial_seed: int | None = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[Any, dict[str, Any]]:
        """Start trial ``seed`` as ``Simulation(config, seed)``; no seed: the next one of
        the env's ``np_random`` stream. ``options`` are accepted and unused."""
        super().reset(seed=seed)
        self.trial_seed, _ = next_trial_seed(seed, self.np_random)
        self.core.start(self.trial_seed)
        self._show()
        return self.core.observation(0), self.core.info(0)

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        core = self.core
        if core.sim is None:
            raise RuntimeError("call reset() before step()")
        reward = core.advance([command(action)])[0]
        self._show()
        truncated = core.steps >= self.max_cycles
        return core.observation(0), reward, False, truncated, core.info(0)


def register_envs() -> None:
    """Register ``patchsort/PatchSort-v0`` with Gymnasium (idempotent)."""
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="patchsort.env.single:PatchSortEnv")
