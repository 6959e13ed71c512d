"""Tables from stored trials: ``trials.csv`` (long form) and ``summary.csv`` (per cell).

A *cell* is one combination of grid values (controller, robot count, and any other grid
fields). Per cell, ``summary.csv`` gives completion at the end and at half-time (mean,
sample standard deviation, min, max; at the end also the 95 % confidence interval of the
mean, Student's t), the lowest and highest over the trials of each trial's *peak* completion
(its highest logged value: the paper's Fig. 7a quantity, "the highest percentage completion
that is reached or exceeded in all five trials", is ``peak_min``), the time to 40 % completion
over the trials that reached it (mean, std, max, how many reached it) and how many trials
reached 100 % at any logged step (the paper does not require 100 % to be maintained).
After those come the two time metrics of the authors' code (src/analysis/Analyze.java): the
time to 50 % (its ``TARGET_PERCENT_COMPLETION``), summarised as the time to 40 %, and the
time-weighted completion (``metrics.time_weighted_completion``, a fraction; mean, std and
95 % CI). Both are computed from the logged rows, so trial files of every format have them.
Undefined values (the std of one trial, the time to 40 % of a cell where no trial reached it)
are empty fields.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.stats import t as student_t

from patchsort.experiments.grid import value_text
from patchsort.experiments.store import StoredTrial
from patchsort.metrics import time_to, time_weighted_completion
from patchsort.outputs import fmt

#: the completion level the paper compares speeds at (its Fig. 7b)
LEVEL = 40.0
#: the level the authors' code times (Analyze.java, ``TARGET_PERCENT_COMPLETION = 50f``)
CODE_LEVEL = 50.0

SUMMARY_STATS = ["trials", "steps",
                 "final_mean", "final_std", "final_min", "final_max",
                 "final_ci_low", "final_ci_high",
                 "half_mean", "half_std", "half_min", "half_max",
                 "peak_min", "peak_max",
                 "t40_mean", "t40_std", "t40_max", "t40_reached", "reached_100",
                 "t50_mean", "t50_std", "t50_max", "t50_reached",
                 "twc_mean", "twc_std", "twc_ci_low", "twc_ci_high"]


@dataclass(frozen=True)
class TrialStats:
    """The numbers of one trial that the summary and the claims use.

    ``final`` and ``half`` are the completion at the end and at half-time; ``peak`` is the
    highest completion at any logged step (the paper counts a level as reached even if it is
    later lost); ``t40`` and ``t50`` the first logged steps at 40 % and 50 % (None if never);
    ``twc`` the time-weighted completion (a fraction, ``metrics.time_weighted_completion``).
    """

    seed: int
    steps: int
    final: float
    half: float
    t40: int | None
    reached_100: bool
    peak: float
    t50: int | None
    twc: float
    series: tuple[np.ndarray, np.ndarray] = field(repr=False, compare=False)


def trial_stats(trial: StoredTrial) -> TrialStats:
    """The ``TrialStats`` of one stored trial, from its logged rows and layouts."""
    r = trial.result
    i = r.columns.index("completion")
    rows = np.asarray(r.rows, dtype=float).reshape(-1, len(r.columns))
    steps, completion = rows[:, 0], rows[:, i]
    final = r.layouts[-1].metrics[i - 1]
    half = r.layouts[1].metrics[i - 1]
    peak = max(float(completion.max()) if len(completion) else 0.0, final)
    return TrialStats(seed=r.seed, steps=r.steps, final=final, half=half,
                      t40=time_to(steps, completion, LEVEL),
                      reached_100=peak >= 100.0 - 1e-9, peak=peak,
                      t50=time_to(steps, completion, CODE_LEVEL),
                      twc=time_weighted_completion(steps, completion),
                      series=(steps, completion))


@dataclass(frozen=True)
class Cell:
    """One grid cell's trials: ``group`` holds the values of the group columns."""

    group: tuple[Any, ...]
    trials: tuple[TrialStats, ...]

    def label(self, names: Sequence[str], skip: Sequence[str] = ("robots",)) -> str:
        """A series label: the controller and any other grid values, without ``skip``."""
        parts = [value_text(v) if n == "controller" else f"{n.split('.')[-1]}={value_text(v)}"
                 for n, v in zip(names, self.group, strict=True) if n not in skip]
        return " ".join(parts)


def _std(x: Sequence[float]) -> float:
    return float(np.std(x, ddof=1)) if len(x) >= 2 else math.nan


def _ci95(x: Sequence[float]) -> tuple[float, float]:
    """95 % confidence interval of the mean (Student's t); nan for fewer than 2 trials."""
    if len(x) < 2:
        return math.nan, math.nan
    half = float(student_t.ppf(0.975, len(x) - 1)) * _std(x) / math.sqrt(len(x))
    m = float(np.mean(x))
    return m - half, m + half


def cell_row(cell: Cell) -> list[float]:
    """The statistics of ``SUMMARY_STATS`` for one cell (nan where undefined)."""
    final = [t.final for t in cell.trials]
    half = [t.half for t in cell.trials]
    peak = [t.peak for t in cell.trials]
    twc = [t.twc for t in cell.trials]
    return [len(cell.trials), max(t.steps for t in cell.trials),
            float(np.mean(final)), _std(final), min(final), max(final), *_ci95(final),
            float(np.mean(half)), _std(half), min(half), max(half), min(peak), max(peak),
            *_times([t.t40 for t in cell.trials]), sum(t.reached_100 for t in cell.trials),
            *_times([t.t50 for t in cell.trials]),
            float(np.mean(twc)), _std(twc), *_ci95(twc)]


def _times(times: Sequence[int | None]) -> list[float]:
    """Mean, std and max over the trials that reached a level, and how many did."""
    hit = [float(t) for t in times if t is not None]
    if not hit:
        return [math.nan, math.nan, math.nan, 0]
    return [float(np.mean(hit)), _std(hit), max(hit), len(hit)]


def cells(trials: list[StoredTrial], group_names: Sequence[str]) -> list[Cell]:
    """Trials grouped by cell, in the order cells first appear (the task order)."""
    groups: dict[tuple[Any, ...], list[TrialStats]] = {}
    for t in trials:
        key = tuple(t.params[n] for n in group_names)
        groups.setdefault(key, []).append(trial_stats(t))
    return [Cell(k, tuple(v)) for k, v in groups.items()]


def _field(v: Any) -> str:
    if isinstance(v, float) and math.isnan(v):
        return ""
    if isinstance(v, bool | int | float):
        return fmt(v) if not isinstance(v, bool) else str(v).lower()
    return str(v)


def _csv(header: Sequence[str], rows: list[list[Any]]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for row in rows:
        w.writerow([_field(v) for v in row])
    return buf.getvalue()


def summary_csv_text(cell_list: list[Cell], group_names: Sequence[str]) -> str:
    rows = [[*c.group, *cell_row(c)] for c in cell_list]
    return _csv([*group_names, *SUMMARY_STATS], rows)


def trials_csv_text(trials: list[StoredTrial], group_names: Sequence[str]) -> str:
    """Every logged row of every trial: group columns, seed, then the metric columns."""
    if not trials:
        return ",".join([*group_names, "seed", "step", "completion"]) + "\n"
    columns = list(trials[0].result.columns)
    rows = [[*(t.params[n] for n in group_names), t.result.seed, *r]
            for t in trials for r in t.result.rows]
    return _csv([*group_names, "seed", *columns], rows)


def read_summary_csv(text: str) -> list[dict[str, str]]:
    """``summary.csv`` back as dicts of text (for tests and other tools)."""
    return list(csv.DictReader(io.StringIO(text)))
