"""The comparison's statistics on hand-made numbers: Holm, one-sided tests, t intervals."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats as sps

from patchsort.experiments.stats import (
    PairTest,
    adjust,
    holm,
    mean_band,
    mean_ci,
    one_sided_p,
    pairwise,
)


def test_holm_by_hand() -> None:
    """m = 4: sorted 0.01, 0.02, 0.03, 0.04 -> x4, x3, x2, x1 = 0.04, 0.06, 0.06, 0.04,
    made non-decreasing -> 0.04, 0.06, 0.06, 0.06; given in another order, kept in it."""
    got = holm([0.03, 0.01, 0.04, 0.02])
    assert got == pytest.approx([0.06, 0.04, 0.06, 0.06])


def test_holm_rejects_less_than_the_raw_pvalues_and_more_than_bonferroni() -> None:
    p = [0.01, 0.016, 0.02, 0.3]  # raw: 3 below 0.05; Bonferroni (x4): 1; Holm: 3
    q = holm(p)
    assert sum(x <= 0.05 for x in p) == 3
    assert sum(min(1, 4 * x) <= 0.05 for x in p) == 1
    assert list(q <= 0.05) == [True, True, True, False]
    assert q[3] == pytest.approx(0.3)


def test_holm_caps_at_one_and_skips_nan() -> None:
    q = holm([0.5, math.nan, 0.9])
    assert math.isnan(q[1])
    assert q[0] == pytest.approx(1.0) and q[2] == pytest.approx(1.0)  # 2 tests, not 3
    assert math.isnan(holm([math.nan])[0])


def test_holm_matches_its_definition_on_random_pvalues() -> None:
    """Adjusted p of the k-th smallest = max over j <= k of min(1, (m - j) p_(j))."""
    rng = np.random.default_rng(5)
    p = rng.uniform(0, 0.2, 17)
    order = np.argsort(p)
    m = len(p)
    want = np.empty(m)
    for k, i in enumerate(order):
        want[i] = max(min(1.0, (m - j) * p[order[j]]) for j in range(k + 1))
    assert holm(p) == pytest.approx(want)


def test_one_sided_direction() -> None:
    high, low = [9.0, 8.0, 7.0, 10.0, 11.0], [1.0, 2.0, 3.0, 0.0, 4.0]
    exact = 1 / math.comb(10, 5)  # all five above all five: the smallest exact p
    assert one_sided_p(high, low, higher_is_better=True) == pytest.approx(exact)
    assert one_sided_p(high, low, higher_is_better=False) == pytest.approx(1.0)
    assert one_sided_p(low, high, higher_is_better=False) == pytest.approx(exact)  # sooner
    assert one_sided_p([1.0, 1.0], [1.0, 1.0], True) == 1.0
    assert math.isnan(one_sided_p([], [1.0], True))


def test_pairwise_tests_every_ordered_pair_and_adjust_marks_the_right_ones() -> None:
    values = {"a": [10.0, 11, 12, 13, 14, 15], "b": [1.0, 2, 3, 4, 5, 6],
              "c": [1.5, 2.5, 3.5, 4.5, 5.5, 6.5]}
    tests = adjust(pairwise("final", 3, values, higher_is_better=True))
    assert {(t.better, t.worse) for t in tests} == {
        ("a", "b"), ("a", "c"), ("b", "a"), ("b", "c"), ("c", "a"), ("c", "b")}
    sig = {(t.better, t.worse) for t in tests if t.significant}
    assert sig == {("a", "b"), ("a", "c")}  # b and c overlap: neither beats the other
    raw = {(t.better, t.worse): t.p for t in tests}
    assert raw[("a", "b")] == pytest.approx(1 / math.comb(12, 6))
    assert all(t.p_holm >= t.p for t in tests)


def test_a_raw_win_can_be_lost_to_the_correction() -> None:
    """p = 0.03 alone is significant; among 5 tests (Holm x5 for the smallest) it is not."""
    lone = adjust([PairTest("final", 2, "a", "b", 0.03)])
    assert lone[0].significant
    many = adjust([PairTest("final", 2, "a", "b", 0.03)]
                  + [PairTest("final", 2, "x", f"y{i}", 0.5) for i in range(4)])
    assert not many[0].significant and many[0].p_holm == pytest.approx(0.15)


def test_mean_ci_is_scipys_t_interval_and_covers_the_mean() -> None:
    x = [52.0, 61.0, 47.5, 70.0, 58.0, 66.0]
    m, lo, hi = mean_ci(x)
    want = sps.t.interval(0.95, len(x) - 1, loc=np.mean(x), scale=sps.sem(x))
    assert (lo, hi) == pytest.approx(want)
    assert lo < m < hi and m == pytest.approx(np.mean(x))
    assert math.isnan(mean_ci([3.0])[1]) and mean_ci([3.0])[0] == 3.0


@pytest.mark.parametrize("draw", ["normal", "exponential"])
def test_mean_ci_covers_the_true_mean_about_95_percent_of_the_time(draw: str) -> None:
    """2,000 samples of 10 (the comparison's seeds) with a known mean."""
    rng = np.random.default_rng(11)
    samples = rng.normal(50, 10, (2000, 10)) if draw == "normal" else rng.exponential(
        50, (2000, 10))
    _, lo, hi = mean_band(samples.T)  # per sample (column): mean_ci, as tested below
    hits = int(((lo <= 50.0) & (50.0 <= hi)).sum())
    # normal: 95 % +- 1 %; exponential (skewed) is known to fall a little short
    assert (0.94 <= hits / 2000 <= 0.96) if draw == "normal" else (0.89 <= hits / 2000 < 0.95)


def test_mean_band_is_mean_ci_at_every_step() -> None:
    rng = np.random.default_rng(2)
    ys = rng.uniform(0, 100, (7, 5))
    mean, low, high = mean_band(ys)
    for j in range(5):
        assert (mean[j], low[j], high[j]) == pytest.approx(mean_ci(ys[:, j]))
    one = mean_band(ys[:1])
    assert list(one[1]) == list(one[0]) == list(one[2])
