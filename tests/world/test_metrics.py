"""Cluster metrics: the paper's grid rule, the distance rule, completion and time to X."""

from __future__ import annotations

import numpy as np
import pytest

from patchsort.metrics import distance_clusters, grid_clusters, sorting_metrics, time_to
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
