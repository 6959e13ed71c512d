"""The env is the trial: seeding as Simulation(config, seed), many steps reproducible, and
ControllerPolicy driving every agent gives exactly the metrics of ``patchsort run``."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

pytest.importorskip("pettingzoo")

import gymnasium  # noqa: E402

from patchsort.config import Config  # noqa: E402
from patchsort.env import ENV_ID, ControllerPolicy, parallel_env  # noqa: E402
from patchsort.simulation import Simulation  # noqa: E402
from patchsort.world.state import WorldState  # noqa: E402
from tests.env.env_helpers import light_config  # noqa: E402


def same_state(a: WorldState, b: WorldState) -> bool:
    return all(np.array_equal(getattr(a, f), getattr(b, f))
               for f in ("puck_xy", "puck_colour", "robot_xy", "robot_heading"))


def rollout(env: Any, seed: int, steps: int, action_seed: int) -> list[tuple[Any, ...]]:
    """Observations, rewards, truncations and infos of ``steps`` random-action steps."""
    rng = np.random.default_rng(action_seed)
    obs, infos = env.reset(seed=seed)
    out: list[tuple[Any, ...]] = [(obs, infos)]
    for _ in range(steps):
        actions = {a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.agents}
        obs, rew, _, trunc, infos = env.step(actions)
        out.append((obs, rew, trunc, infos))
    return out


def equal(a: Any, b: Any) -> bool:
    """Exact equality of nested dicts, tuples, arrays and percepts."""
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(equal(a[k], b[k]) for k in a)
    if isinstance(a, tuple | list):
        return len(a) == len(b) and all(equal(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and np.array_equal(a, b)
    return bool(a == b)


def test_same_seed_and_actions_give_identical_episodes_for_many_steps() -> None:
    # PettingZoo's seed test looked at one step only before a recent fix: here 40 steps
    # of observations (every mode), rewards, truncations and infos must agree exactly
    kw = {"config": light_config(), "obs": "rgb+labels+percept", "max_cycles": 1000}
    first = rollout(parallel_env(**kw), seed=11, steps=40, action_seed=5)
    again = rollout(parallel_env(**kw), seed=11, steps=40, action_seed=5)
    assert equal(first, again)
    other = rollout(parallel_env(**kw), seed=12, steps=5, action_seed=5)
    assert not equal(first[:6], other)


def test_reset_reseeds_the_whole_trial_as_simulation_does() -> None:
    config = light_config()
    env = parallel_env(config=config, max_cycles=1000)
    env.reset(seed=4)
    for _ in range(30):  # move away from the start, then reseed
        env.step({a: np.array([1.0, 0.5], np.float32) for a in env.agents})
    env.reset(seed=9)
    assert same_state(env.simulation.state(), Simulation(config, 9).state())
    # and every robot's stream restarts too: the scripted trial from here is trial 9's
    policy = ControllerPolicy("seeker").reset(env)
    obs, infos = env.reset(seed=9)
    for _ in range(40):
        obs, *_, infos = env.step(policy.actions(obs, infos))
    sim = Simulation(config, 9)
    sim.step(40)
    assert same_state(env.simulation.state(), sim.state())


def test_unseeded_resets_follow_from_the_last_seed() -> None:
    env = parallel_env(config=light_config(), max_cycles=1000)
    env.reset(seed=3)
    env.reset()
    after_three = env.trial_seed
    env.reset(seed=3)
    env.reset()
    assert env.trial_seed == after_three and after_three != 3


def test_controller_policy_gives_exactly_the_metrics_of_patchsort_run() -> None:
    # the paper's world and camera, SEEKER on every robot; a finer metrics log shows more
    config = Config.paper().with_overrides({"metrics.log_every": 10})
    steps = 150
    env = parallel_env(config=config, max_cycles=steps)
    obs, infos = env.reset(seed=3)
    policy = ControllerPolicy("seeker").reset(env)
    seen = set()
    while env.agents:
        obs, _, _, _, infos = env.step(policy.actions(obs, infos))
        seen |= set(policy.behaviours().values())
    run = Simulation(config, 3)  # what patchsort run --seed 3 steps
    run.step(steps)
    assert env.simulation.log == run.log
    assert same_state(env.simulation.state(), run.state())
    assert {"escape", "colour_back_up"} <= seen  # blind cycles were replayed on the way


def test_single_agent_env_with_the_controller_for_robot_0_is_the_scripted_trial() -> None:
    config = light_config(**{"robots.count": 3, "metrics.log_every": 10})
    env = gymnasium.make(ENV_ID, config=config, others="seeker", max_cycles=60)
    obs, info = env.reset(seed=2)
    policy = ControllerPolicy("seeker").reset(env)
    truncated = False
    while not truncated:
        obs, _, _, truncated, info = env.step(policy.act("robot_0", info))
    run = Simulation(config, 2)
    run.step(60)
    assert env.unwrapped.simulation.log == run.log
    assert same_state(env.unwrapped.simulation.state(), run.state())


def test_actions_that_are_not_two_finite_numbers_or_missing_are_refused() -> None:
    env = parallel_env(config=light_config(), max_cycles=1000)
    env.reset(seed=1)
    with pytest.raises(ValueError, match="action"):
        env.step({"robot_0": np.array([np.nan, 0.0]), "robot_1": np.zeros(2)})
    with pytest.raises(ValueError, match="robot_1"):
        env.step({"robot_0": np.zeros(2)})
