"""Clusters from blobs (control.clusters), the ExtremaSelector's draws, dead reckoning."""

from __future__ import annotations

import math

import numpy as np
import pytest
from baseline_helpers import AREA, GREEN, RED, blob_at, config, percept

from patchsort.control.clusters import (
    ClusterView,
    ExtremaSelector,
    deposit_prob,
    pickup_prob,
    select_target,
)
from patchsort.control.odometry import Odometry

D = 6.3


def view() -> ClusterView:
    return ClusterView(config())


def test_ground_point_inverts_bearing_and_distance() -> None:
    v = view()
    for x, y in ((20.0, 0.0), (15.0, 12.0), (30.0, -25.0)):
        gx, gy = v.ground_point(blob_at(x, y))
        assert (gx, gy) == pytest.approx((x, y), abs=1e-9)


def test_sizes_come_from_area_and_pucks_outside_the_map_are_unseen() -> None:
    v = view()
    seen = v.see(percept(blob_at(20.0, 0.0, pucks=3), blob_at(20.0, 25.0, GREEN),
                         blob_at(40.0, 0.0), blob_at(20.0, -31.0)))
    assert sorted((c.colour, c.size) for c in seen.raw) == [(RED, 3), (GREEN, 1)]


def test_pucks_closer_than_one_and_a_half_diameters_join() -> None:
    v = view()
    near = v.see(percept(blob_at(20.0, 0.0), blob_at(20.0, 1.5 * D - 0.1)))
    far = v.see(percept(blob_at(20.0, 0.0), blob_at(20.0, 1.5 * D + 0.1)))
    other = v.see(percept(blob_at(20.0, 0.0), blob_at(20.0, D, GREEN)))
    assert [c.size for c in near.raw] == [2]
    assert [c.size for c in far.raw] == [1, 1]
    assert sorted(c.colour for c in other.raw) == [RED, GREEN]
    (c,) = near.raw
    assert (c.x, c.y) == pytest.approx((20.0, (1.5 * D - 0.1) / 2), abs=1e-6)


def test_the_held_puck_joins_the_cluster_it_touches() -> None:
    v = view()
    front = v.held_x + D + 0.2
    seen = v.see(percept(blob_at(front, 0.0, GREEN), carrying=GREEN))
    assert seen.carried is not None and seen.carried.size == 2
    alone = v.see(percept(blob_at(front + 10.0, 0.0, GREEN), carrying=GREEN))
    assert alone.carried is not None and alone.carried.size == 1


def test_filters_as_the_code_filter_clusters() -> None:
    v = view()
    # inside the left turning circle (centre 12.5 cm left of the camera): unreachable
    assert not v.reachable(2.0, 12.0) and v.reachable(20.0, 0.0)
    seen = v.see(percept(blob_at(20.0, 0.0, near_robot=True), blob_at(20.0, 20.0),
                         blob_at(3.0, 12.0)))
    assert [(round(c.x), round(c.y)) for c in seen.kept] == [(20, 20)]
    # laden: only the carried colour, and not beside another colour's cluster
    laden = v.see(percept(blob_at(25.0, -15.0, GREEN), blob_at(25.0, 15.0),
                          blob_at(25.0, 15.0 + D, GREEN), blob_at(25.0, -20.0, RED),
                          carrying=RED))
    assert laden.kept == []
    laden = v.see(percept(blob_at(25.0, 15.0), blob_at(25.0, -20.0, RED), carrying=RED))
    assert [round(c.y) for c in laden.kept] == [15, -20]


def _frequency(select_once, n: int) -> float:  # type: ignore[no-untyped-def]
    return sum(select_once() for _ in range(n)) / n


@pytest.mark.parametrize("largest", [False, True])
def test_extrema_selector_probabilities_match_deneubourg(largest: bool) -> None:
    """Over many draws the extreme cluster is chosen with (k1/(k1+s))^2 unladen, (s/(k2+s))^2
    laden, and never another; a binomial 4.5-sigma bound per size (fails 1 in 150,000)."""
    v = view()
    rng = np.random.default_rng(11)
    sel = ExtremaSelector(1.0, 8.0, rng)
    n = 20_000
    for size in (1, 2, 3, 6, 10):
        other = 12 if not largest else 1  # a cluster the rule must never pick
        carrying = RED if largest else None
        p = percept(blob_at(20.0, 15.0, pucks=size), blob_at(25.0, -15.0, pucks=other),
                    carrying=carrying)
        seen = v.see(p)
        picks = [sel.select(seen.kept, largest) for _ in range(n)]
        chosen = [c for c in picks if c is not None]
        assert all(c.size == size for c in chosen)
        expect = deposit_prob(size, 8.0) if largest else pickup_prob(size, 1.0)
        sigma = math.sqrt(expect * (1 - expect) / n)
        assert abs(len(chosen) / n - expect) < 4.5 * sigma, (size, len(chosen) / n, expect)


def test_deneubourg_formulae_and_always_flags() -> None:
    assert pickup_prob(1, 1.0) == pytest.approx(0.25)
    assert deposit_prob(8, 8.0) == pytest.approx(0.25)
    v = view()
    seen = v.see(percept(blob_at(20.0, 0.0, pucks=4)))
    always = ExtremaSelector(-1.0, -1.0, np.random.default_rng(0))
    assert always.select(seen.kept, largest=False) is not None
    lone = v.see(percept(blob_at(20.0, 0.0)))
    iso = ExtremaSelector(1.0, 8.0, np.random.default_rng(0), always_isolated=True)
    assert all(iso.select(lone.kept, largest=False) is not None for _ in range(50))


def test_ties_go_to_the_cluster_nearer_the_mid_line_and_pickup_isolates_an_edge_puck() -> None:
    v = view()
    seen = v.see(percept(blob_at(20.0, 20.0), blob_at(25.0, -4.0)))
    sel = ExtremaSelector(-1.0, 8.0, np.random.default_rng(0))
    chosen = sel.select(seen.kept, largest=False)
    assert chosen is not None and round(chosen.y) == -4
    big = v.see(percept(blob_at(25.0, 10.0, pucks=2), blob_at(25.0, 10.0 - D)))
    one = select_target(ExtremaSelector(-1.0, 8.0, np.random.default_rng(0)), v, big,
                        largest=False, isolate=True)
    assert one is not None and one.size == 1 and round(one.y) == round(10.0 - D)


def test_odometry_integrates_commands_at_settled_speeds() -> None:
    cfg = config()
    odo = Odometry(cfg)
    step = cfg.physics.substeps * cfg.physics.dt
    for _ in range(10):
        odo.advance((1.0, 0.0))
    assert (odo.x, odo.y) == pytest.approx((10 * cfg.robots.max_speed * step, 0.0))
    for _ in range(5):
        odo.advance((0.0, 1.0))
    assert odo.heading == pytest.approx(5 * cfg.robots.max_turn_rate * step)
    wx, wy = odo.to_world(3.0, -2.0)
    assert odo.to_robot(wx, wy) == pytest.approx((3.0, -2.0))


def test_the_lone_puck_areas_come_from_the_facts_unless_the_config_sets_them() -> None:
    """A cluster view counts a blob's pucks by the lone-puck area at its range: the config's
    constant or table where it sets one, else the camera's table handed over in the facts;
    with neither it refuses, naming the way out."""
    from patchsort.config import Config
    from patchsort.control.clusters import FIRST_RANGE
    from patchsort.percept import SensorFacts

    facts = SensorFacts(puck_area_by_range=(20.0, 22.0, 24.0))
    paper = Config.paper()
    view = ClusterView(paper, facts)
    assert view._area(FIRST_RANGE) == 20.0 and view._area(FIRST_RANGE + 1.5) == 23.0
    table = paper.with_overrides({"controller.clusters.area_by_range": [30.0, 31.0]})
    assert ClusterView(table, facts)._area(FIRST_RANGE + 1) == 31.0
    assert ClusterView(config(), facts)._area(FIRST_RANGE) == AREA  # area_of_one
    with pytest.raises(ValueError, match="area_by_range: .*controller_facts"):
        ClusterView(paper)
