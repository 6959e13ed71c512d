"""Rewards of the environment: by name, or any callable of the world before and after.

- ``"completion_delta"`` (the default): the change in completion since the last step, as a
  fraction of all pucks (one puck joining its colour's largest cluster of 30 pucks: +1/30),
  the same for every agent; an episode's rewards sum to its completion gain.
- ``"clusters"``: the decrease in the number of clusters over all colours since the last
  step (two clusters merging: +1), the same for every agent.
- ``"shaped"``: ``completion_delta`` plus ``SHAPED_CLUSTER_WEIGHT`` (0.5) times the cluster
  count's decrease as a fraction of all pucks (two clusters merging: +0.5/P), the same for
  every agent. Completion moves only when a puck joins its colour's *largest* cluster;
  merging two smaller same-colour clusters (two lone pucks pushed together) is progress it
  does not see, and this term rewards it, at half a completion step. Both terms are
  differences of a function of the layout, so an episode's rewards sum to its completion
  gain plus 0.5 x (clusters at the start - clusters at the end) / P: no loop of splits and
  merges earns anything, and the best episode is still the one that ends best sorted.
- a callable ``reward(previous, current) -> float | Sequence[float]`` of two
  ``WorldState``: one value for every agent, or one per robot in agent order.

Completion and clusters are the metrics of ``patchsort.metrics`` under the config's cluster
rule. They are recomputed only when some puck moved into another grid cell (the grid rule
reads nothing finer), so a step that only turns robots costs no labelling.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from patchsort.config import Config
from patchsort.metrics import cluster_sizes
from patchsort.world.state import WorldState

RewardFn = Callable[[WorldState, WorldState], "float | Sequence[float]"]
NAMES = ("completion_delta", "clusters", "shaped")

#: ``"shaped"``: the weight of the cluster-count decrease (per puck) next to completion's
SHAPED_CLUSTER_WEIGHT = 0.5


class ClusterTracker:
    """Completion (fraction) and cluster count of the latest layout, cached per layout key."""

    def __init__(self, config: Config) -> None:
        self.config = config
        self._key: bytes | None = None
        #: (completion as a fraction, clusters) of the layout last asked about
        self.value = (0.0, 0)

    def _layout_key(self, state: WorldState) -> bytes:
        """What the metrics depend on: grid cells per puck, or the exact positions."""
        c = self.config
        if c.metrics.rule == "grid":
            corner = np.array([-c.table.length / 2, -c.table.width / 2])
            cells = np.maximum(np.floor((state.puck_xy - corner) / c.pucks.diameter), 0)
            return cells.astype(np.int64).tobytes() + state.puck_colour.tobytes()
        return state.puck_xy.tobytes() + state.puck_colour.tobytes()

    def __call__(self, state: WorldState) -> tuple[float, int]:
        key = self._layout_key(state)
        if key != self._key:
            sizes = cluster_sizes(state.puck_xy, state.puck_colour,
                                  len(self.config.pucks.colours), self.config)
            n = state.n_pucks
            largest = sum(int(s[0]) for s in sizes if len(s))
            self.value = (largest / n if n else 1.0, sum(len(s) for s in sizes))
            self._key = key
        return self.value


class Reward:
    """The per-agent rewards of each step.

    Args:
        spec: a name of ``NAMES`` or a callable (see the module docstring).
        config: the trial's config (cluster rule, table, pucks).
        n_agents: number of robots.
    """

    def __init__(self, spec: str | RewardFn, config: Config, n_agents: int) -> None:
        if isinstance(spec, str) and spec not in NAMES:
            raise ValueError(f"reward: {spec!r} is not a reward (choose from "
                             f"{', '.join(NAMES)}, or pass a callable)")
        if not isinstance(spec, str) and not callable(spec):
            raise ValueError(f"reward: expected a name ({', '.join(NAMES)}) or a callable, "
                             f"got {type(spec).__name__}")
        self.spec = spec
        self.n = n_agents
        self.tracker = ClusterTracker(config)
        self._last: WorldState | None = None

    def reset(self, state: WorldState) -> None:
        """Start an episode at ``state``."""
        self._last = state
        if isinstance(self.spec, str):
            self.tracker(state)

    def __call__(self, state: WorldState) -> list[float]:
        """The rewards of the step that led from the last state to ``state``."""
        assert self._last is not None, "reset first"
        previous, self._last = self._last, state
        if isinstance(self.spec, str):
            before = self.tracker.value
            after = self.tracker(state)
            return [named_reward(self.spec, before, after, state.n_pucks)] * self.n
        assert callable(self.spec)
        got = self.spec(previous, state)
        if isinstance(got, int | float | np.floating | np.integer):
            return [float(got)] * self.n
        values = [float(v) for v in got]
        if len(values) != self.n:
            raise ValueError(f"reward: the callable gave {len(values)} values for "
                             f"{self.n} agents")
        return values


def named_reward(name: str, before: tuple[float, int], after: tuple[float, int],
                 n_pucks: int) -> float:
    """The reward ``name`` of a step from the layout ``before`` to ``after``, each given as
    (completion as a fraction, cluster count) (``ClusterTracker``)."""
    completion = after[0] - before[0]
    merged = float(before[1] - after[1])
    if name == "completion_delta":
        return completion
    if name == "clusters":
        return merged
    assert name == "shaped", name
    return completion + SHAPED_CLUSTER_WEIGHT * merged / max(n_pucks, 1)
