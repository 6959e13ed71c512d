"""The statistics of a controller comparison: confidence intervals, one-sided tests, Holm.

Kept apart from the tables and the report so that each piece can be checked on hand-made
numbers (``tests/experiments/test_compare_stats.py``).

* **Confidence intervals** of a mean are Student's t intervals, ``mean +- t(0.975, n-1) *
  s / sqrt(n)``, as ``summary.csv``'s ``final_ci`` already is. A percentile bootstrap was the
  alternative; with the 10 seeds of a comparison it is too narrow (2,000 normal samples of
  10, 2,000 resamples each: the percentile interval covered the mean 91.5 % of the time, the
  t interval 95.5 %), and the t interval needs no generator.
* **Tests** are one-sided Mann-Whitney U tests (``scipy.stats.mannwhitneyu``) of "A is
  better than B" for every ordered pair of controllers: rank tests need no normality, and
  they treat trials that never reached a level (counted as reaching it after the end) by
  rank alone, which is all that is known of them.
* **Multiple comparisons**: Holm's step-down correction of the family's p-values. It
  controls the family-wise error rate (the chance of *any* false "A beats B" in the family)
  under any dependence between the tests, and our tests share their samples (the same
  trials enter every pair a controller is in). Benjamini-Hochberg
  (``scipy.stats.false_discovery_control``) controls only the expected share of false
  findings and assumes positive dependence; a ranking a user is to trust should contain no
  false ordering, so Holm, which is also uniformly more powerful than Bonferroni.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.stats import mannwhitneyu
from scipy.stats import t as student_t

#: the confidence level of every interval, and the family-wise error rate of the tests
CONFIDENCE = 0.95
ALPHA = 0.05


def mean_ci(x: Sequence[float], confidence: float = CONFIDENCE) -> tuple[float, float, float]:
    """Mean and Student's t confidence interval of the mean of ``x``.

    Returns:
        ``(mean, low, high)``; the bounds are nan for fewer than two values, the mean is
        nan for none.
    """
    a = np.asarray(x, dtype=float)
    if len(a) == 0:
        return math.nan, math.nan, math.nan
    m = float(a.mean())
    if len(a) < 2:
        return m, math.nan, math.nan
    half = float(student_t.ppf(0.5 + confidence / 2, len(a) - 1)) * float(a.std(ddof=1))
    half /= math.sqrt(len(a))
    return m, m - half, m + half


def mean_band(ys: np.ndarray, confidence: float = CONFIDENCE
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per column of ``ys`` (trials x steps), the mean and its t confidence band: what
    ``mean_ci`` gives column by column (band = mean for one trial)."""
    y = np.asarray(ys, dtype=float)
    mean = y.mean(axis=0)
    n = y.shape[0]
    if n < 2:
        return mean, mean.copy(), mean.copy()
    half = float(student_t.ppf(0.5 + confidence / 2, n - 1)) * y.std(axis=0, ddof=1)
    half /= math.sqrt(n)
    return mean, mean - half, mean + half


def one_sided_p(a: Sequence[float], b: Sequence[float], higher_is_better: bool) -> float:
    """p-value of the one-sided Mann-Whitney U test that ``a`` is better than ``b``.

    Better is larger when ``higher_is_better`` (completion), smaller otherwise (times).
    All values equal: 1 (no evidence either way); a side empty: nan.
    """
    if not len(a) or not len(b):
        return math.nan
    if np.ptp(np.concatenate([np.asarray(a, float), np.asarray(b, float)])) == 0:
        return 1.0
    alternative = "greater" if higher_is_better else "less"
    return float(mannwhitneyu(a, b, alternative=alternative).pvalue)


def holm(pvalues: Sequence[float]) -> np.ndarray:
    """Holm's step-down adjusted p-values, in the input's order.

    Sorted ascending, the i-th smallest (from 0) of m p-values is multiplied by ``m - i``,
    made non-decreasing along the sorted order and capped at 1. A hypothesis is rejected at
    family-wise level alpha when its adjusted p-value is <= alpha. nan p-values (untestable
    pairs) stay nan and do not count in m.
    """
    p = np.asarray(pvalues, dtype=float)
    out = np.full(p.shape, math.nan)
    ok = np.flatnonzero(~np.isnan(p))
    if not len(ok):
        return out
    order = ok[np.argsort(p[ok], kind="stable")]
    m = len(order)
    scaled = p[order] * (m - np.arange(m))
    out[order] = np.minimum(np.maximum.accumulate(scaled), 1.0)
    return out


@dataclass(frozen=True)
class PairTest:
    """One ordered pair's test: is ``better`` better than ``worse``?

    ``p`` is the raw one-sided p-value, ``p_holm`` the Holm-adjusted one within its family
    (nan until ``adjust``); ``significant`` is ``p_holm <= ALPHA``.
    """

    metric: str
    robots: int
    better: str
    worse: str
    p: float
    p_holm: float = math.nan

    @property
    def significant(self) -> bool:
        return not math.isnan(self.p_holm) and self.p_holm <= ALPHA


def pairwise(metric: str, robots: int, values: Mapping[str, Sequence[float]],
             higher_is_better: bool) -> list[PairTest]:
    """One-sided tests of every ordered pair of the controllers in ``values`` (name ->
    per-trial values of ``metric`` at ``robots`` robots), in name order, unadjusted."""
    names = list(values)
    return [PairTest(metric, robots, a, b, one_sided_p(values[a], values[b], higher_is_better))
            for a in names for b in names if a != b]


def adjust(tests: Sequence[PairTest]) -> list[PairTest]:
    """The tests with ``p_holm`` filled in, the whole sequence taken as one family."""
    adjusted = holm([t.p for t in tests])
    return [PairTest(t.metric, t.robots, t.better, t.worse, t.p, float(q))
            for t, q in zip(tests, adjusted, strict=True)]
