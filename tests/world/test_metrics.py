"""Cluster metrics: the paper's grid rule, the distance rule, completion, time to X and the
authors' time-weighted completion."""

from __future__ import annotations

import math

import numpy as np
import pytest

from patchsort.metrics import (
    distance_clusters,
    grid_clusters,
    sorting_metrics,
    time_to,
    time_weighted_completion,
)
from tests.conftest import wander_config


def test_grid_rule_links_8_neighbours_only() -> None:
    d = 6.3
    xy = np.array([[0.5, 0.5], [0.5 + d, 0.5 + d], [0.5 + 3 * d, 0.5]]) * 1.0
    labels = grid_clusters(xy, d)
    assert labels[0] == labels[1] != labels[2]


def test_distance_rule_uses_link_distance() -> None:
    xy = np.array([[0.0, 0.0], [9.0, 0.0], [19.0, 0.0]])
    labels = distance_clusters(xy, 9.45)
    assert labels[0] == labels[1] != labels[2]


@pytest.mark.parametrize("rule", ["grid", "distance"])
def test_completion_of_a_sorted_and_a_scattered_layout(rule: str) -> None:
    cfg = wander_config(**{"metrics.rule": rule})
    d = cfg.pucks.diameter
    # each colour a tight row of 10 touching pucks, rows far apart: sorted
    sorted_xy = np.array([[-30 + i * d, -40 + 40 * k] for k in range(3) for i in range(10)])
    colour = np.repeat(np.arange(3), 10)
    m = sorting_metrics(sorted_xy, colour, cfg)
    assert m.completion == 100.0 and m.n_clusters == 3 and m.largest == (10, 10, 10)
    # every puck alone: 1 per colour in the largest cluster -> 10 %
    grid = np.array([[-80 + 16 * (i % 10), -40 + 16 * (i // 10)] for i in range(30)], float)
    m = sorting_metrics(grid, colour, cfg)
    assert m.completion == pytest.approx(10.0) and m.n_clusters == 30
    assert m.mean == (1.0, 1.0, 1.0)


def test_time_to_level() -> None:
    steps = np.array([0, 100, 200, 300])
    comp = np.array([10.0, 30.0, 45.0, 39.0])
    assert time_to(steps, comp, 40) == 200
    assert time_to(steps, comp, 50) is None


def test_time_to_50_is_the_first_step_at_or_above_it() -> None:
    steps = np.array([0, 100, 200, 300, 400])
    comp = np.array([10.0, 49.9, 50.0, 20.0, 80.0])
    assert time_to(steps, comp, 50) == 200  # reached exactly, then lost: still 200


def test_time_weighted_completion_of_a_hand_made_series() -> None:
    """Analyze.java: sum(step * completion / 100) / sum(step)."""
    steps = np.array([0, 100, 200, 300])
    comp = np.array([10.0, 30.0, 45.0, 39.0])
    want = (100 * 0.30 + 200 * 0.45 + 300 * 0.39) / (100 + 200 + 300)
    assert time_weighted_completion(steps, comp) == pytest.approx(want)  # 0.395
    assert time_weighted_completion(steps, np.full(4, 100.0)) == pytest.approx(1.0)
    assert time_weighted_completion(steps, np.zeros(4)) == 0.0


def test_time_weighted_completion_weighs_late_rows_more() -> None:
    """The same values late rather than early score higher; step 0 weighs nothing."""
    steps = np.arange(0, 1001, 100)
    rising = np.linspace(10, 90, len(steps))
    assert time_weighted_completion(steps, rising) > time_weighted_completion(
        steps, rising[::-1])
    other_start = rising.copy()
    other_start[0] = 99.0
    assert time_weighted_completion(steps, other_start) == time_weighted_completion(
        steps, rising)


def test_time_weighted_completion_of_step_0_alone_is_undefined() -> None:
    assert math.isnan(time_weighted_completion(np.array([0]), np.array([50.0])))


def test_compiled_grid_cluster_sizes_agree_with_scipy_labelling() -> None:
    """``cluster_sizes``' union-find gives, per colour, the sizes of the components
    ``scipy.ndimage.label`` finds in the occupied grid (``grid_clusters``), on crowded
    random layouts (shared cells, diagonal chains, pucks past the table's corner) and on
    a single colour's empty set."""
    from patchsort.metrics import cluster_sizes

    cfg = wander_config()
    d, corner = cfg.pucks.diameter, (-cfg.table.size_x / 2, -cfg.table.size_y / 2)
    rng = np.random.default_rng(11)
    for trial in range(200):
        n = int(rng.integers(0, 60))
        spread = rng.choice([15.0, 40.0, cfg.table.size_x / 2 + 5])
        xy = rng.uniform(-spread, spread, (n, 2))
        colour = rng.integers(0, 3 if trial % 7 else 2, n)  # sometimes colour 2 has none
        got = cluster_sizes(xy, colour, 3, cfg)
        for k in range(3):
            labels = grid_clusters(xy[colour == k], d, corner)
            counts = np.bincount(labels) if len(labels) else np.zeros(0, dtype=np.int64)
            want = np.sort(counts[counts > 0])[::-1]
            assert got[k].tolist() == want.tolist(), (trial, k)
