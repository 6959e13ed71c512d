"""The trial behind every patchsort environment: seeding, the phases, observations, rewards.

An environment step is the simulation's own tick with the policy in the middle:
``advance(commands)`` with the agents' actions, then ``sense`` for the next observations
(every agent, and the scripted robots whose controllers read a frame). Rendering and vision
are pure functions of the world, so rendering a frame the robot's controller would have
skipped changes nothing in the trial; the physics and every robot's random stream are those
of ``Simulation(config, seed)``.

DESIGN: an environment is copied (pickle, cloudpickle, ``copy.deepcopy``: what SuperSuit,
Gymnasium's vector envs, RLlib and multiprocessing do) as its episode's *record*: the trial
seed and the agents' commands since the reset. Unpickling rebuilds the trial and replays
the record, so a copy continues bit for bit as the original would. Copying the physics
engine's state instead would not: pymunk copies a space without Chipmunk's cached contact
impulses, so a copied world drifts from the original within a few steps. A replay costs
what the steps cost (about a second per thousand steps); a copy made right after ``reset``,
as SuperSuit's, replays nothing.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces

from patchsort.camera.cache import camera_for
from patchsort.env.display import top_view, top_view_shape
from patchsort.env.observations import Observer
from patchsort.env.options import EnvOptions
from patchsort.env.rewards import Reward
from patchsort.simulation import Sensed, Simulation

#: trial seeds drawn for resets without a seed lie in [0, SEED_RANGE)
SEED_RANGE = 2**31

#: every agent's action: forward and turn, the behaviours' command
ACTION_SPACE_ARGS: dict[str, Any] = {"low": -1.0, "high": 1.0, "shape": (2,),
                                     "dtype": np.float32}


def command(action: Any) -> tuple[float, float]:
    """An action as the drive command ``(forward, turn)``, clipped to [-1, 1].

    The values are taken at the precision given (a float64 action is not rounded to
    float32), so a policy that reproduces a controller reproduces its commands exactly.
    """
    a = np.asarray(action, dtype=np.float64).reshape(-1)
    if a.shape == (2,):
        forward, turn = a.tolist()  # Python floats: math's test costs less than numpy's
        if math.isfinite(forward) and math.isfinite(turn):
            return (min(1.0, max(-1.0, forward)), min(1.0, max(-1.0, turn)))
    raise ValueError(f"action: expected two finite numbers (forward, turn), got {action!r}")


def next_trial_seed(seed: int | None, stream: np.random.Generator | None
                    ) -> tuple[int, np.random.Generator]:
    """The trial seed of a reset and the stream later unseeded resets draw from.

    ``reset(seed=s)`` runs trial ``s`` (as ``Simulation(config, s)``) and restarts the
    stream from ``s``; ``reset()`` draws the next trial seed from the stream (seeded from
    the operating system if no seed was ever given), so a seeded env's later episodes are
    reproducible too.
    """
    if seed is not None:
        return int(seed), np.random.default_rng(int(seed))
    stream = np.random.default_rng() if stream is None else stream
    return int(stream.integers(SEED_RANGE)), stream


class Core:
    """One environment's trial and what is read from it.

    Robots ``0 .. agents-1`` are driven by the policy; the others by their own controllers
    (``controller.name``), exactly as in ``Simulation``.

    Args:
        options: the resolved keyword arguments.
        agents: how many robots the policy drives (default: all of them).
    """

    def __init__(self, options: EnvOptions, agents: int | None = None) -> None:
        self.options = options
        self.config = options.config
        self.n = options.config.robots.count
        self.agents = self.n if agents is None else agents
        self.calibration = camera_for(self.config).calibration
        self.observer = Observer(options.obs, self.calibration, options.n_blobs, self.config)
        self.reward = Reward(options.reward, self.config, self.n)
        self.state_space = spaces.Box(0, 255, top_view_shape(self.config, options.state_scale),
                                      dtype=np.uint8)
        self.sim: Simulation | None = None
        self.sensed: Sensed | None = None
        #: the episode's record: its trial seed and the agents' commands of every step
        self.seed: int | None = None
        self.history: list[list[tuple[float, float]]] = []

    def start(self, seed: int) -> None:
        """A new trial, exactly ``Simulation(config, seed)``, and its first ``sense``."""
        self.sim = Simulation(self.config, seed)
        self.seed, self.history = seed, []
        self.reward.reset(self.sim.state())
        self.sense()

    @property
    def steps(self) -> int:
        return 0 if self.sim is None else self.sim.steps_done

    def sense(self) -> Sensed:
        """Percepts (and label images if the observation needs them) of every agent and of
        the scripted robots whose controllers read this step's frame."""
        assert self.sim is not None, "reset first"
        which = None if self.agents == self.n else [
            *range(self.agents), *(i for i in self.sim.wanted() if i >= self.agents)]
        self.sensed = self.sim.sense(which, labels=self.observer.needs_labels)
        return self.sensed

    def observation(self, i: int) -> Any:
        """Robot ``i``'s observation of the last ``sense``."""
        s, sim = self.sensed, self.sim
        assert s is not None and sim is not None and s.percepts[i] is not None, \
            "robot not sensed"
        labels = None if s.labels is None else s.labels[i]
        state = sim.state()  # the state sensed: ``sense`` ends every reset and step
        assert state.step == s.step, "observation of a state not sensed"
        return self.observer(s.percepts[i], labels, state, i)  # type: ignore[arg-type]

    def info(self, i: int) -> dict[str, Any]:
        """Robot ``i``'s info: the exact ``Percept`` its observation was made from."""
        assert self.sensed is not None
        return {"percept": self.sensed.percepts[i], "step": self.sensed.step}

    def advance(self, commands: Sequence[tuple[float, float]]) -> list[float]:
        """Drive the agents with ``commands`` (one per agent) and the other robots with their
        controllers' commands, step the world and sense it; the rewards, per robot."""
        sim, sensed = self.sim, self.sensed
        assert sim is not None and sensed is not None, "reset first"
        if len(commands) != self.agents:
            raise ValueError(f"commands: expected {self.agents}, got {len(commands)}")
        own = [sim.controllers[i].act(sensed.percepts[i]) for i in range(self.agents, self.n)]
        self.history.append(list(commands))
        sim.advance([*commands, *own])
        rewards = self.reward(sim.state())
        self.sense()
        return rewards

    def __getstate__(self) -> dict[str, Any]:
        """The episode's record instead of the trial (the physics engine holds C memory,
        and a copied engine would drift: see the module's DESIGN)."""
        state = self.__dict__.copy()
        state["sim"] = state["sensed"] = None
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Rebuild the trial and replay the record: the copy is where the original is."""
        self.__dict__.update(state)
        if self.seed is None:
            return
        history = self.history
        self.start(self.seed)
        for commands in history:
            self.advance(commands)

    def state(self) -> np.ndarray:
        """The global top view of the table now."""
        assert self.sim is not None, "reset first"
        return top_view(self.sim.state(), self.config, self.options.state_scale)
