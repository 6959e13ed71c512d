"""A comparison of controllers as numbers: the experiment, its per-cell intervals, the
pairwise tests and the ranking, from stored trials alone.

``patchsort compare`` runs every registered controller over robot counts with seeds (an
``ExperimentSpec`` whose report kind is ``"compare"``). From its stored trials this module
computes, per controller and robot count, four metrics with 95 % confidence intervals
(``stats.mean_ci``):

* ``final``: completion at the last step (%);
* ``t40``, ``t50``: the first logged step at 40 % (the paper's level) and 50 % (the authors'
  code's, Analyze.java); a trial that never reached the level counts as reaching it one log
  interval after the end, so the mean and its interval are then lower bounds (the table says
  how many trials reached it);
* ``twc``: the authors' time-weighted completion (``metrics.time_weighted_completion``).

Then, per metric, one-sided Mann-Whitney tests of every ordered pair of controllers at every
robot count, Holm-corrected with the metric's tests over all robot counts as one family
(``stats``), and a ranking: per robot count by mean time-weighted completion (the code's
one-number summary of a trial), overall by the mean of those ranks.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass

from patchsort.config import Config
from patchsort.experiments.grid import Axis, ExperimentSpec
from patchsort.experiments.stats import ALPHA, CONFIDENCE, PairTest, adjust, mean_ci, pairwise
from patchsort.experiments.summary import Cell, TrialStats
from patchsort.outputs import fmt

#: the defaults of ``patchsort compare`` (issue 13: robots 2-5, 10 seeds, 20,000 steps)
ROBOTS = (2, 3, 4, 5)
SEEDS = 10
STEPS = 20_000
#: the metric the ranking orders by
RANK_METRIC = "twc"


def _late(t: TrialStats) -> float:
    """One log interval after the end: when a trial that never reached a level counts."""
    steps = t.series[0]
    every = float(steps[1] - steps[0]) if len(steps) > 1 else 1.0
    return float(t.steps) + every


def _time(value: int | None, t: TrialStats) -> float:
    return float(value) if value is not None else _late(t)


@dataclass(frozen=True)
class Metric:
    """One compared quantity: its name, words, whether more is better, its per-trial value
    and, for a time to a level, whether the trial reached the level (None: always)."""

    name: str
    title: str
    higher_is_better: bool
    value: Callable[[TrialStats], float]
    reached: Callable[[TrialStats], bool] | None = None

    @property
    def timed(self) -> bool:
        return self.reached is not None


METRICS = (
    Metric("final", "completion at the end (%)", True, lambda t: t.final),
    Metric("t40", "time to 40 % (steps)", False, lambda t: _time(t.t40, t),
           lambda t: t.t40 is not None),
    Metric("t50", "time to 50 % (steps)", False, lambda t: _time(t.t50, t),
           lambda t: t.t50 is not None),
    Metric("twc", "time-weighted completion", True, lambda t: t.twc),
)
BY_NAME = {m.name: m for m in METRICS}


def compare_spec(controllers: Sequence[str], robots: Sequence[int] = ROBOTS,
                 seeds: int = SEEDS, steps: int = STEPS, base: Config | None = None,
                 seed_base: int = 0) -> ExperimentSpec:
    """The comparison as an experiment: every controller x robot count, ``seeds`` trials
    each (seeds ``seed_base`` ...), ``steps`` control steps, on ``base`` (default the
    paper's config), written up as a comparison."""
    config = (base or Config.paper()).with_overrides({"experiment.steps": steps})
    axes = (Axis("controller.name", tuple(controllers)), Axis("robots.count", tuple(robots)))
    return ExperimentSpec(base_toml=config.to_toml(), axes=axes, trials=seeds,
                          seed_base=seed_base, report="compare")


@dataclass(frozen=True)
class CellStat:
    """One metric of one controller at one robot count: mean and 95 % CI over the trials,
    and how many trials reached the level (all of them for untimed metrics)."""

    controller: str
    robots: int
    metric: str
    trials: int
    mean: float
    ci_low: float
    ci_high: float
    reached: int


@dataclass(frozen=True)
class Rank:
    """A controller's place: its rank by mean time-weighted completion at each robot count
    (1 = best, ties share the better rank), their mean, and its significant wins and losses
    on that metric (Holm-adjusted, over all robot counts)."""

    controller: str
    place: int
    mean_rank: float
    ranks: dict[int, int]
    wins: int
    losses: int


@dataclass(frozen=True)
class Comparison:
    """Everything the comparison report shows, computed from the cells."""

    controllers: tuple[str, ...]
    robots: tuple[int, ...]
    stats: tuple[CellStat, ...]
    tests: tuple[PairTest, ...]
    ranking: tuple[Rank, ...]
    per_trial: tuple[dict[str, float | int | str | None], ...]
    end_step: int = 0

    def stat(self, controller: str, robots: int, metric: str) -> CellStat | None:
        return next((s for s in self.stats if (s.controller, s.robots, s.metric)
                     == (controller, robots, metric)), None)


def _by_cell(cells: Sequence[Cell], names: Sequence[str]
             ) -> dict[tuple[str, int], tuple[TrialStats, ...]]:
    ci, ri = list(names).index("controller"), list(names).index("robots")
    return {(str(c.group[ci]), int(c.group[ri])): c.trials for c in cells}


def cell_stats(by: dict[tuple[str, int], tuple[TrialStats, ...]]) -> list[CellStat]:
    """Every metric of every cell, with its interval."""
    out = []
    for (ctrl, r), trials in by.items():
        for m in METRICS:
            mean, low, high = mean_ci([m.value(t) for t in trials])
            out.append(CellStat(ctrl, r, m.name, len(trials), mean, low, high,
                                sum(m.reached is None or m.reached(t) for t in trials)))
    return out


def all_tests(by: dict[tuple[str, int], tuple[TrialStats, ...]], controllers: Sequence[str],
              robots: Sequence[int]) -> list[PairTest]:
    """Per metric, the one-sided tests of every ordered pair at every robot count, Holm-
    adjusted with that metric's tests as one family."""
    out: list[PairTest] = []
    for m in METRICS:
        family: list[PairTest] = []
        for r in robots:
            values = {c: [m.value(t) for t in by[(c, r)]] for c in controllers if (c, r) in by}
            family += pairwise(m.name, r, values, m.higher_is_better)
        out += adjust(family)
    return out


def _ranks(means: dict[str, float]) -> dict[str, int]:
    """Competition ranks (1 = highest mean; equal means share the better rank)."""
    return {c: 1 + sum(v > means[c] for v in means.values()) for c in means}


def ranking(stats: Sequence[CellStat], tests: Sequence[PairTest], controllers: Sequence[str],
            robots: Sequence[int]) -> list[Rank]:
    """Places by the mean over robot counts of each count's rank by mean ``RANK_METRIC``;
    ties broken by more significant wins, then fewer losses, then the higher mean of
    ``RANK_METRIC`` over every robot count, then name."""
    per_r: dict[int, dict[str, int]] = {}
    for r in robots:
        means = {s.controller: s.mean for s in stats if s.robots == r
                 and s.metric == RANK_METRIC and not math.isnan(s.mean)}
        per_r[r] = _ranks(means)
    sig = [t for t in tests if t.metric == RANK_METRIC and t.significant]
    rows = []
    for c in controllers:
        ranks = {r: per_r[r][c] for r in robots if c in per_r[r]}
        mean_rank = sum(ranks.values()) / len(ranks) if ranks else math.nan
        overall = [s.mean for s in stats if s.controller == c and s.metric == RANK_METRIC
                   and not math.isnan(s.mean)]
        level = sum(overall) / len(overall) if overall else -math.inf
        rows.append((c, mean_rank, ranks, sum(t.better == c for t in sig),
                     sum(t.worse == c for t in sig), level))
    rows.sort(key=lambda x: (math.inf if math.isnan(x[1]) else x[1], -x[3], x[4], -x[5], x[0]))
    return [Rank(c, i + 1, mr, rk, w, lo) for i, (c, mr, rk, w, lo, _) in enumerate(rows)]


def comparison(cells: Sequence[Cell], names: Sequence[str]) -> Comparison:
    """The comparison of the stored cells (controllers in task order, robots ascending)."""
    by = _by_cell(cells, names)
    controllers = tuple(dict.fromkeys(c for c, _ in by))
    robots = tuple(sorted({r for _, r in by}))
    stats = cell_stats(by)
    tests = all_tests(by, controllers, robots)
    per_trial = tuple({"controller": c, "robots": r, "seed": t.seed, "steps": t.steps,
                       "final": t.final, "t40": t.t40, "t50": t.t50, "twc": t.twc}
                      for (c, r), trials in by.items() for t in trials)
    end = max((t.steps for trials in by.values() for t in trials), default=0)
    return Comparison(controllers, robots, tuple(stats), tuple(tests),
                      tuple(ranking(stats, tests, controllers, robots)), per_trial, end)


# ---- files --------------------------------------------------------------------------------
def _text(v: float | int | str | None) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    return fmt(v) if isinstance(v, int | float) else str(v)


def _csv(header: Sequence[str], rows: Sequence[Sequence[float | int | str | None]]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows([[_text(v) for v in row] for row in rows])
    return buf.getvalue()


def stats_csv_text(comp: Comparison) -> str:
    """``comparison.csv``: one row per controller, robot count and metric."""
    fields = ["controller", "robots", "metric", "trials", "mean", "ci_low", "ci_high",
              "reached"]
    return _csv(fields, [[getattr(s, f) for f in fields] for s in comp.stats])


def tests_csv_text(comp: Comparison) -> str:
    """``pairwise.csv``: one row per ordered pair, robot count and metric."""
    return _csv(["metric", "robots", "better", "worse", "p", "p_holm", "significant"],
                [[t.metric, t.robots, t.better, t.worse, t.p, t.p_holm,
                  str(t.significant).lower()] for t in comp.tests])


def _clean(v: object) -> object:
    """nan as null, so that the JSON is standard JSON."""
    if isinstance(v, float) and math.isnan(v):
        return None
    if isinstance(v, dict):
        return {str(k): _clean(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_clean(x) for x in v]
    return v


def comparison_json_text(comp: Comparison) -> str:
    """``comparison.json``: the method, every cell's intervals, every test, the ranking and
    every trial's numbers."""
    data = {
        "method": {"confidence": CONFIDENCE, "interval": "Student's t of the mean",
                   "test": "one-sided Mann-Whitney U (scipy.stats.mannwhitneyu), every "
                           "ordered pair at every robot count",
                   "correction": "Holm, per metric over all robot counts", "alpha": ALPHA,
                   "never_reached": "counted as one log interval after the end",
                   "ranking": f"mean over robot counts of the rank by mean {RANK_METRIC}",
                   "metrics": {m.name: {"title": m.title,
                                        "higher_is_better": m.higher_is_better}
                               for m in METRICS}},
        "controllers": list(comp.controllers), "robots": list(comp.robots),
        "cells": [asdict(s) for s in comp.stats],
        "tests": [{**asdict(t), "significant": t.significant} for t in comp.tests],
        "ranking": [asdict(r) for r in comp.ranking],
        "trials": list(comp.per_trial),
    }
    return json.dumps(_clean(data), indent=1) + "\n"
