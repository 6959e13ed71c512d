"""The ``"shaped"`` reward: completion delta plus half a completion step per cluster merged,
step by step, summing to the change of the two metrics; the default stays completion delta."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pettingzoo")

from patchsort.env import parallel_env  # noqa: E402
from patchsort.env.options import resolve  # noqa: E402
from patchsort.env.rewards import SHAPED_CLUSTER_WEIGHT  # noqa: E402
from patchsort.layouts import layout_overrides  # noqa: E402
from patchsort.metrics import sorting_metrics  # noqa: E402
from tests.env.env_helpers import light_config  # noqa: E402


def rewards_of(name: str, steps: int) -> tuple[list[float], object, object]:
    """robot_0's rewards under ``name`` with two robots driving straight through two of the
    sorted layout's clusters; the world state at the start and at the end."""
    layout = layout_overrides("sorted")
    layout["layout.robots"] = [[-75.0, -14.5, 0.0], [25.0, 30.5, 180.0]]
    env = parallel_env(config=light_config(**layout), reward=name, max_cycles=1000)
    env.reset(seed=3)
    start = env.simulation.state()
    got = []
    for _ in range(steps):
        _, rewards, *_ = env.step({a: np.array([1.0, 0.0]) for a in env.agents})
        assert len(set(rewards.values())) == 1  # the same for every agent
        got.append(rewards["robot_0"])
    return got, start, env.simulation.state()


def test_shaped_is_completion_delta_plus_the_weighted_cluster_decrease_per_puck() -> None:
    completion, _, _ = rewards_of("completion_delta", 60)
    clusters, _, _ = rewards_of("clusters", 60)
    shaped, start, end = rewards_of("shaped", 60)
    n = start.n_pucks  # type: ignore[attr-defined]
    expected = [c + SHAPED_CLUSTER_WEIGHT * k / n for c, k in zip(completion, clusters,
                                                                  strict=True)]
    assert shaped == pytest.approx(expected, abs=1e-12)
    assert any(k != 0 for k in clusters) and any(c != 0 for c in completion)
    config = light_config()
    a = sorting_metrics(start.puck_xy, start.puck_colour, config)  # type: ignore[attr-defined]
    b = sorting_metrics(end.puck_xy, end.puck_colour, config)  # type: ignore[attr-defined]
    total = (b.completion - a.completion) / 100 + 0.5 * (a.n_clusters - b.n_clusters) / n
    assert sum(shaped) == pytest.approx(total, abs=1e-9)


def test_the_default_reward_is_still_completion_delta_and_bad_names_are_refused() -> None:
    assert resolve(config=light_config()).reward == "completion_delta"
    with pytest.raises(ValueError, match="reward: 'shape' is not a reward .*shaped"):
        parallel_env(config=light_config(), reward="shape")
