"""Cache Consensus (CacheConsController.java) on hand-made percepts: the cache rules."""

from __future__ import annotations

import numpy as np
import pytest
from baseline_helpers import CAM, GREEN, PINK, RED, blob_at, config, percept

from patchsort.control.cachecons import CacheConsController, State
from patchsort.percept import Percept


def controller(seed: int = 0, **overrides: object) -> CacheConsController:
    return CacheConsController(config(**overrides), np.random.default_rng(seed))


def look(ctl: CacheConsController, p: Percept) -> None:
    """One frame's cache pass, the robot standing still at its odometry origin."""
    ctl.update_caches(ctl.view.see(p))


def cache_at(ctl: CacheConsController, colour: int) -> tuple[float, float]:
    """The colour's cache point in the camera frame (the robot has not moved)."""
    c = ctl.caches[colour]
    assert c is not None
    return (c[0] - CAM, c[1])


def test_a_cache_is_adopted_when_a_visible_cluster_is_larger_than_remembered() -> None:
    ctl = controller()
    look(ctl, percept(blob_at(20.0, 10.0, pucks=2)))
    assert cache_at(ctl, RED) == pytest.approx((20.0, 10.0)) and ctl.remembered[RED] == 2
    look(ctl, percept(blob_at(25.0, -15.0, pucks=2)))  # not larger: kept
    assert cache_at(ctl, RED) == pytest.approx((20.0, 10.0))
    look(ctl, percept(blob_at(25.0, -15.0, pucks=3)))  # larger: replaced
    assert cache_at(ctl, RED) == pytest.approx((25.0, -15.0)) and ctl.remembered[RED] == 3
    assert ctl.caches[GREEN] is None and ctl.caches[PINK] is None


def test_the_remembered_size_grows_with_the_cache_cluster_seen_again() -> None:
    ctl = controller()
    look(ctl, percept(blob_at(20.0, 0.0, pucks=2)))
    # the same cluster, grown: it holds the cache point, so the size is updated in place
    look(ctl, percept(blob_at(21.0, 0.0, pucks=5)))
    assert ctl.remembered[RED] == 5 and cache_at(ctl, RED) == pytest.approx((20.0, 0.0))


def test_a_new_cache_must_be_larger_than_every_other_colour_cache_within_50_cm() -> None:
    ctl = controller()
    look(ctl, percept(blob_at(20.0, 0.0, GREEN, pucks=4)))
    assert ctl.remembered[GREEN] == 4
    # a red cluster of 4 (not larger) 20 cm from the green cache: refused
    look(ctl, percept(blob_at(30.0, 17.0, RED, pucks=4)))
    assert ctl.caches[RED] is None and ctl.caches[GREEN] is not None
    # one of 5 is larger: accepted, and the green cache is forgotten
    look(ctl, percept(blob_at(30.0, 17.0, RED, pucks=5)))
    assert cache_at(ctl, RED) == pytest.approx((30.0, 17.0))
    assert ctl.caches[GREEN] is None and ctl.remembered[GREEN] == 0


def test_a_cache_beyond_the_separation_distance_is_accepted_and_both_kept() -> None:
    ctl = controller(**{"controller.cachecons.separation_distance": 20.0})
    look(ctl, percept(blob_at(20.0, -10.0, GREEN, pucks=4)))
    look(ctl, percept(blob_at(20.0, 15.0, RED, pucks=1)))  # 25 cm away
    assert ctl.caches[RED] is not None and ctl.caches[GREEN] is not None


def test_other_separation_rules() -> None:
    iso = controller(**{"controller.cachecons.cache_separation": "accept_isolated"})
    look(iso, percept(blob_at(20.0, 0.0, GREEN)))
    look(iso, percept(blob_at(25.0, 10.0, RED, pucks=9)))
    assert iso.caches[RED] is None and iso.caches[GREEN] is not None
    old = controller(**{"controller.cachecons.cache_separation": "nullify_old"})
    look(old, percept(blob_at(20.0, 0.0, GREEN, pucks=9)))
    look(old, percept(blob_at(25.0, 10.0, RED)))
    assert old.caches[RED] is not None and old.caches[GREEN] is None


def test_cache_clusters_are_not_picked_from_and_homing_deposits_at_the_cache() -> None:
    ctl = controller(**{"controller.cachecons.k1": -1.0})  # always take a pick-up target
    ctl.act(percept(blob_at(20.0, 0.0, pucks=3)))
    assert ctl.caches[RED] is not None
    assert ctl.state is State.PU_SCAN  # the only cluster holds the cache: no target
    ctl2 = controller(**{"controller.cachecons.k1": -1.0})
    ctl2.act(percept(blob_at(25.0, -15.0, pucks=3), blob_at(20.0, 15.0)))
    assert ctl2.state is State.PU_TARGET and ctl2.goal is not None
    assert round(ctl2.goal.y) == 15


def test_a_colour_without_a_cache_is_spat_out() -> None:
    # a carried green with a green cache elsewhere refused by the red cache beside it
    ctl = controller()
    look(ctl, percept(blob_at(20.0, 0.0, RED, pucks=6)))
    command = ctl.act(percept(blob_at(ctl.view.held_x + 6.5, 0.0, RED, pucks=6),
                              carrying=GREEN))
    assert ctl.caches[GREEN] is None and ctl.state is State.SPIT_OUT
    assert command[0] < 0  # backing out
