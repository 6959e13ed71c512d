"""The distance rule against the authors' code's completion (src/analysis/Analyze.java,
clusters by LocalMap.extractClusters): a hand-computed layout, and the code's active
threshold in cm (``metrics.link_units``)."""

from __future__ import annotations

import numpy as np
import pytest

from patchsort.metrics import sorting_metrics
from tests.conftest import wander_config


def test_distance_rule_completion_of_a_hand_computed_layout() -> None:
    """Analyze.java's completion, worked by hand. Link 1.5 diameters = 9.45 cm.

    red: A(0, 0) - B(9.0, 0) - C(18.4, 0) chain (9.0, 9.4 < 9.45); D(30, 0) - E(30, 9.4);
    F(30, 18.9) is 9.5 from E: alone. Clusters 3, 2, 1.
    green: G(0, 40) - H(6.3, 40) - I(6.3, 49.3) - J(12.6, 49.3) zigzag (6.3, 9.3, 6.3);
    K(60, 40) alone. Clusters 4, 1.
    Completion = (3 + 4) / 11 pucks = 63.6 %; 5 clusters; means 2.0 and 2.5."""
    cfg = wander_config(**{"metrics.rule": "distance", "pucks.colours": ["red", "green"]})
    xy = np.array([[0, 0], [9.0, 0], [18.4, 0], [30, 0], [30, 9.4], [30, 18.9],
                   [0, 40], [6.3, 40], [6.3, 49.3], [12.6, 49.3], [60, 40]], float)
    colour = np.array([0] * 6 + [1] * 5)
    m = sorting_metrics(xy, colour, cfg)
    assert m.largest == (3, 4) and m.clusters == (3, 2) and m.n_clusters == 5
    assert m.completion == pytest.approx(100.0 * 7 / 11)
    assert m.mean == pytest.approx((2.0, 2.5))


def test_distance_link_in_cm_is_the_codes_active_threshold() -> None:
    """``link_units = "cm"`` with 1.5: LocalMap.CLUSTER_DISTANCE_THRESHOLD = 1.5f as the
    code's Analyze.java applies it to puck centres. Touching pucks (6.3 cm apart) never
    link, so a sorted table scores one puck per colour; in diameters (9.45 cm) it is 100 %."""
    d = 6.3
    rows = np.array([[-30 + i * d, -40 + 40 * k] for k in range(3) for i in range(10)])
    colour = np.repeat(np.arange(3), 10)
    base = {"metrics.rule": "distance", "metrics.link_distance": 1.5}
    diam = sorting_metrics(rows, colour, wander_config(**base))
    cm = sorting_metrics(rows, colour, wander_config(**base, **{"metrics.link_units": "cm"}))
    assert diam.completion == 100.0 and diam.n_clusters == 3
    assert cm.completion == pytest.approx(10.0) and cm.n_clusters == 30
    # centres 1.4 cm apart (overlapping pucks) do link at 1.5 cm, 1.6 cm apart do not
    near = np.array([[0.0, 0.0], [1.4, 0.0], [3.0, 0.0]])
    cm1 = sorting_metrics(near, np.zeros(3, int), wander_config(
        **base, **{"metrics.link_units": "cm", "pucks.colours": ["red"]}))
    assert cm1.largest == (2,) and cm1.clusters == (2,)
