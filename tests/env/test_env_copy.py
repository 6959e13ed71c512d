"""Every environment copies (pickle, cloudpickle, deepcopy) before and after ``reset`` and in
mid-episode, as SuperSuit, Gymnasium's vector envs, RLlib and multiprocessing need: a copy
is independent of its original and continues bit for bit as the original does."""

from __future__ import annotations

import copy
import pickle
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

pytest.importorskip("pettingzoo")

import cloudpickle  # noqa: E402
import gymnasium  # noqa: E402

from patchsort.env import ENV_ID, env, parallel_env  # noqa: E402
from tests.env.env_helpers import light_config  # noqa: E402

COPIES: dict[str, Callable[[Any], Any]] = {
    "pickle": lambda e: pickle.loads(pickle.dumps(e)),
    "cloudpickle": lambda e: cloudpickle.loads(cloudpickle.dumps(e)),
    "deepcopy": copy.deepcopy,
}


def actions_for(agents: list[str], rng: np.random.Generator) -> dict[str, np.ndarray]:
    return {a: rng.uniform(-1, 1, 2).astype(np.float32) for a in agents}


def parallel_steps(e: Any, steps: int, action_seed: int) -> list[tuple[Any, ...]]:
    """Observations and rewards of ``steps`` random-action steps of a parallel env."""
    rng = np.random.default_rng(action_seed)
    out = []
    for _ in range(steps):
        obs, rew, _, trunc, _ = e.step(actions_for(e.agents, rng))
        out.append((obs, rew, trunc))
    return out


def single_steps(e: Any, steps: int, action_seed: int) -> list[tuple[Any, ...]]:
    rng = np.random.default_rng(action_seed)
    return [e.step(rng.uniform(-1, 1, 2).astype(np.float32))[:4] for _ in range(steps)]


def aec_steps(e: Any, steps: int, action_seed: int) -> list[tuple[Any, ...]]:
    """``steps`` world steps of the AEC form (every agent acts once per world step)."""
    rng = np.random.default_rng(action_seed)
    out = []
    for _ in range(steps * len(e.agents)):
        obs, rew, _, trunc, _ = e.last()
        out.append((obs, rew, trunc))
        e.step(rng.uniform(-1, 1, 2).astype(np.float32))
    return out


def equal(a: Any, b: Any) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(equal(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(equal(x, y) for x, y in zip(a, b, strict=True))
    return bool(np.array_equal(a, b))


KINDS: dict[str, tuple[Callable[[], Any], Callable[[Any, int, int], list[tuple[Any, ...]]]]] = {
    "parallel": (lambda: parallel_env(config=light_config(), max_cycles=60), parallel_steps),
    "aec": (lambda: env(config=light_config(), max_cycles=60), aec_steps),
    # robot 0 learns, robots 1 and 2 run SEEKER: their controllers' state is copied too
    "single": (lambda: gymnasium.make(ENV_ID, config=light_config(), robots=3,
                                      max_cycles=60).unwrapped, single_steps),
}


@pytest.mark.parametrize("how", sorted(COPIES))
@pytest.mark.parametrize("kind", sorted(KINDS))
def test_a_copy_in_mid_episode_continues_as_the_original(kind: str, how: str) -> None:
    make, steps = KINDS[kind]
    original = make()
    original.reset(seed=11)
    steps(original, 8, action_seed=1)
    twin = COPIES[how](original)
    assert equal(steps(twin, 12, action_seed=2), steps(original, 12, action_seed=2))


@pytest.mark.parametrize("how", sorted(COPIES))
@pytest.mark.parametrize("kind", sorted(KINDS))
def test_a_copy_before_or_after_reset_runs_the_same_trial(kind: str, how: str) -> None:
    make, steps = KINDS[kind]
    fresh = make()
    before = COPIES[how](fresh)
    fresh.reset(seed=5)
    after = COPIES[how](fresh)
    before.reset(seed=5)
    expected = steps(fresh, 6, action_seed=3)
    assert equal(steps(before, 6, action_seed=3), expected)
    assert equal(steps(after, 6, action_seed=3), expected)


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_a_copy_is_independent_of_its_original(kind: str) -> None:
    make, steps = KINDS[kind]
    original = make()
    original.reset(seed=2)
    twin = pickle.loads(pickle.dumps(original))
    sim, twin_sim = original.unwrapped.simulation, twin.unwrapped.simulation
    puck_xy = sim.state().puck_xy.copy()
    steps(twin, 10, action_seed=4)  # the copy moves on ...
    assert np.array_equal(sim.state().puck_xy, puck_xy)  # ... not the original
    assert twin_sim is not sim
    assert twin_sim.steps_done == 10 and sim.steps_done == 0


def test_a_copy_reset_with_a_seed_runs_the_seeds_trial() -> None:
    original = parallel_env(config=light_config(), max_cycles=60)
    original.reset(seed=8)
    parallel_steps(original, 5, action_seed=0)
    twin = cloudpickle.loads(cloudpickle.dumps(original))
    twin.reset(seed=21)
    original.reset(seed=21)
    assert equal(parallel_steps(twin, 6, action_seed=9), parallel_steps(original, 6, action_seed=9))
