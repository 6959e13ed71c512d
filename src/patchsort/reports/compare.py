"""The comparison report: figures, tables and ``report.md`` of a ``patchsort compare`` store.

``write_comparison`` is what ``reports.build.build_report`` calls for a store whose manifest says
``report = "compare"`` (after it has written ``trials.csv`` and ``summary.csv``). It reads
nothing but the stored trials' cells and writes:

* ``compare_completion.png``: completion over time per controller, the mean with its 95 %
  confidence band (Student's t at every logged step), one panel per robot count;
* ``compare_metrics.png``: the four metrics against robot count, mean and 95 % CI;
* ``comparison.csv`` (per controller, robot count and metric), ``pairwise.csv`` (every
  one-sided test with its Holm-adjusted p-value) and ``comparison.json`` (all of it, with
  the method and every trial's numbers);
* ``report.md``: setup, provenance, method, the table of intervals, the ranking, the
  significant orderings, the figures.

The numbers are those of ``experiments.comparison``; the plotting functions return what
they drew, so tests check them against the tables rather than pixels.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from patchsort.experiments.comparison import (
    BY_NAME,
    METRICS,
    RANK_METRIC,
    Comparison,
    comparison,
    comparison_json_text,
    stats_csv_text,
    tests_csv_text,
)
from patchsort.experiments.grid import ExperimentSpec
from patchsort.experiments.stats import ALPHA, mean_band
from patchsort.experiments.summary import Cell
from patchsort.outputs import atomic_write
from patchsort.reports.common import mixed_note, num, save_figure, setup_lines

FIGURES = ("compare_completion.png", "compare_metrics.png")
#: y limits of the bounded metrics' panels (completion in %, time-weighted as a fraction)
LIMITS = {"final": (0.0, 105.0), "twc": (0.0, 1.05)}
TABLES = ("comparison.csv", "pairwise.csv", "comparison.json")


def _grid(n: int) -> tuple[int, int]:
    """Rows and columns of panels for ``n`` robot counts (two columns from 3 on)."""
    cols = n if n <= 2 else 2
    return math.ceil(n / cols), cols


def plot_completion_bands(cells: Sequence[Cell], names: Sequence[str], path: Path
                          ) -> dict[str, dict[int, dict[str, list[float]]]]:
    """Mean completion over time with its 95 % t band, per controller, a panel per robot
    count; returns controller -> robots -> step, mean, low, high."""
    ci, ri = list(names).index("controller"), list(names).index("robots")
    robots = sorted({int(c.group[ri]) for c in cells})
    controllers = list(dict.fromkeys(str(c.group[ci]) for c in cells))
    rows, cols = _grid(len(robots))
    fig = Figure(figsize=(4.2 * cols, 3.2 * rows))
    axes = fig.subplots(rows, cols, squeeze=False, sharex=True, sharey=True).ravel()
    data: dict[str, dict[int, dict[str, list[float]]]] = {}
    for c in cells:
        ctrl, r = str(c.group[ci]), int(c.group[ri])
        ax = axes[robots.index(r)]
        n = min(len(t.series[0]) for t in c.trials)
        steps = c.trials[0].series[0][:n]
        mean, low, high = mean_band(np.array([t.series[1][:n] for t in c.trials]))
        colour = f"C{controllers.index(ctrl) % 10}"
        ax.plot(steps, mean, color=colour, label=ctrl, linewidth=1.2)
        ax.fill_between(steps, low, high, color=colour, alpha=0.18, linewidth=0)
        data.setdefault(ctrl, {})[r] = {"step": steps.tolist(), "mean": mean.tolist(),
                                        "low": low.tolist(), "high": high.tolist()}
    for k, ax in enumerate(axes):
        if k >= len(robots):
            ax.set_visible(False)
            continue
        ax.set_title(f"{robots[k]} robots", fontsize=10)
        ax.set_ylim(0, 105)
        ax.grid(alpha=0.3)
        if k % cols == 0:
            ax.set_ylabel("completion (%)")
        if k >= len(robots) - cols:
            ax.set_xlabel("control step")
    axes[0].legend(loc="lower right", fontsize=7)
    fig.suptitle("Completion over time: mean and 95 % confidence band", fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)
    return data


def plot_metrics(comp: Comparison, path: Path) -> dict[str, dict[str, dict[str, list[float]]]]:
    """Each metric against robot count: mean and 95 % CI per controller; returns metric ->
    controller -> robots, mean, low, high."""
    fig = Figure(figsize=(9, 6.4))
    axes = fig.subplots(2, 2, squeeze=False).ravel()
    data: dict[str, dict[str, dict[str, list[float]]]] = {}
    width = 0.5 / max(len(comp.controllers), 1)
    for ax, m in zip(axes, METRICS, strict=True):
        for k, ctrl in enumerate(comp.controllers):
            found = [(r, s) for r in comp.robots if (s := comp.stat(ctrl, r, m.name))]
            x = [float(r) for r, _ in found]
            mean = [s.mean for _, s in found]
            low = [s.ci_low for _, s in found]
            high = [s.ci_high for _, s in found]
            err = np.nan_to_num(np.array([np.subtract(mean, low), np.subtract(high, mean)]))
            xs = np.array(x) + width * (k - (len(comp.controllers) - 1) / 2)
            ax.errorbar(xs, mean, yerr=err.reshape(2, -1), marker="o", markersize=3,
                        capsize=2, color=f"C{k % 10}", label=ctrl, linewidth=1)
            bound = [i for i, (_, s) in enumerate(found) if s.reached < s.trials]
            if bound:  # a lower bound: some trials never reached the level
                ax.plot(xs[bound], np.array(mean)[bound], linestyle="none", marker="o",
                        markersize=7, markerfacecolor="white", color=f"C{k % 10}")
            data.setdefault(m.name, {})[ctrl] = {"robots": x, "mean": mean, "low": low,
                                                 "high": high}
        title = m.title
        if m.timed and comp.end_step:  # times past the end are censored: show where it is
            ax.axhline(comp.end_step, linestyle=":", color="grey", linewidth=0.8)
            ax.set_ylim(0, comp.end_step * 1.15)
        if m.timed:
            title += ", lower is better\n(open marker: a lower bound, not every trial got there)"
        ax.set_title(title, fontsize=8)
        if m.name in LIMITS:
            ax.set_ylim(*LIMITS[m.name])
        ax.set_xticks(list(comp.robots))
        ax.set_xlabel("robots")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best", fontsize=7)
    fig.suptitle("Per controller and robot count: mean and 95 % CI", fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)
    return data


# ---- report.md ------------------------------------------------------------------------------
def _digits(metric: str) -> int:
    return {"final": 1, "twc": 3}.get(metric, 0)


def _interval(comp: Comparison, ctrl: str, r: int, metric: str) -> str:
    """``mean [low, high]``; a time some trials never reached is a lower bound, marked."""
    s = comp.stat(ctrl, r, metric)
    if s is None or math.isnan(s.mean):
        return "–"
    if BY_NAME[metric].timed and s.reached == 0:
        return f"never (0/{s.trials})"
    d = _digits(metric)
    text = num(s.mean, d)
    if not math.isnan(s.ci_low):
        text += f" [{num(s.ci_low, d)}, {num(s.ci_high, d)}]"
    if BY_NAME[metric].timed:
        text = ("≥ " if s.reached < s.trials else "") + text + f" ({s.reached}/{s.trials})"
    return text


def _table(comp: Comparison) -> list[str]:
    head = ["controller", "robots", "trials", *(m.title for m in METRICS)]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for ctrl in comp.controllers:
        for r in comp.robots:
            first = comp.stat(ctrl, r, METRICS[0].name)
            if first is None:
                continue
            out.append(f"| {ctrl} | {r} | {first.trials} | "
                       + " | ".join(_interval(comp, ctrl, r, m.name) for m in METRICS) + " |")
    return out


def _ranking(comp: Comparison) -> list[str]:
    head = ["place", "controller", "mean rank", *(f"rank at {r} robots" for r in comp.robots),
            "significant wins", "significant losses"]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in comp.ranking:
        ranks = [str(row.ranks[r]) if r in row.ranks else "–" for r in comp.robots]
        mean = "–" if math.isnan(row.mean_rank) else f"{row.mean_rank:.2f}"
        out.append(f"| {row.place} | {row.controller} | {mean} | " + " | ".join(ranks)
                   + f" | {row.wins} | {row.losses} |")
    return out


def _orderings(comp: Comparison) -> list[str]:
    """Per robot count and metric, the significant orderings ``A > B (p_holm)``."""
    head = ["robots", *(m.title for m in METRICS)]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in comp.robots:
        cols = []
        for m in METRICS:
            sig = sorted((t for t in comp.tests if t.robots == r and t.metric == m.name
                          and t.significant), key=lambda t: (t.p_holm, t.better, t.worse))
            cols.append("; ".join(f"{t.better} > {t.worse} ({t.p_holm:.2g})" for t in sig)
                        or "none")
        out.append(f"| {r} | " + " | ".join(cols) + " |")
    return out


def _method(comp: Comparison) -> list[str]:
    n = len(comp.controllers)
    return [
        "- **Intervals**: 95 % confidence intervals of the mean over the trials, Student's t "
        "(`mean ± t(0.975, n-1) s/√n`; see `patchsort.experiments.stats` for why not a "
        "bootstrap). Completion bands over time are the same interval at every logged step.",
        "- **Times to 40 % and 50 %**: the first logged step at that completion. A trial that "
        "never reached it counts as reaching it one log interval after the end, so where not "
        "every trial reached it (`k/N` below `N/N`) the mean and its interval are lower bounds, "
        "marked `≥`; `never` where no trial reached it.",
        "- **Time-weighted completion**: the authors' code's measure (BOTSlab/PuckSwarm, "
        "src/analysis/Analyze.java, `timeWeightedCompletion`): the sum over the logged rows of "
        "step × completion / 100 over the sum of the logged steps; a fraction, 1 only if the "
        "table is sorted at every logged step. Late rows weigh more.",
        "- **Tests**: one-sided Mann-Whitney U (`scipy.stats.mannwhitneyu`) of \"A is better "
        "than B\" for each of the "
        f"{n * (n - 1)} ordered pairs of the {n} controllers at each robot count (better = "
        "higher completion, sooner time). Holm's correction, per metric with all its robot "
        f"counts as one family, keeps the chance of any false ordering in a column at "
        f"{ALPHA:g}; Holm rather than Benjamini-Hochberg because a ranking should contain no "
        "false ordering, and it holds however the tests depend on each other (they share "
        "trials). Every test with its raw and adjusted p-value: `pairwise.csv`.",
        f"- **Ranking**: at each robot count the controllers are ranked by mean "
        f"{BY_NAME[RANK_METRIC].title} (the code's one-number summary; equal means share a "
        "rank); the place is by the mean "
        "of those ranks, ties broken by more significant wins on it, then fewer losses, then "
        "the higher mean over all robot counts (in a partly run store, over the robot counts "
        "a controller has trials at). Wins and losses count "
        "the significant orderings of the time-weighted completion over all robot counts.",
    ]


def comparison_markdown(spec: ExperimentSpec, comp: Comparison, n_stored: int,
                        versions: Sequence[str] = ()) -> str:
    """The text of a comparison's ``report.md`` (deterministic: no times, no hosts)."""
    out = ["# Controller comparison", "",
           "Computed by `patchsort report` from the trial files in `trials/` alone: "
           + ", ".join(f"`{c}`" for c in comp.controllers) + ".", "", *mixed_note(versions)]
    out += ["## Setup", "", *setup_lines(spec, n_stored), ""]
    if versions:
        out += ["## Provenance", "", *versions, ""]
    out += ["## Method", "", *_method(comp), "",
            "## Per controller and robot count", "",
            "Mean [95 % CI]; times in control steps, `(k/N)` trials reached the level.", "",
            *_table(comp), "", "Every number: `comparison.csv`, `comparison.json` (with each "
            "trial's); the sweep's usual tables: `summary.csv`, `trials.csv`.", "",
            "## Ranking", "", *_ranking(comp), "",
            "## Significant orderings", "",
            f"`A > B (p)`: A better than B, Holm-adjusted one-sided p ≤ {ALPHA:g}.", "",
            *_orderings(comp), "",
            "## Figures", "",
            "![Completion over time, 95 % bands](compare_completion.png)", "",
            "![Metrics per robot count, 95 % CI](compare_metrics.png)", ""]
    return "\n".join(out)


def write_comparison(root: Path, spec: ExperimentSpec, cells: Sequence[Cell], n_stored: int,
                     versions: Sequence[str] = ()) -> dict[str, Any]:
    """Write the comparison's tables, figures and ``report.md`` into ``root``.

    Returns:
        ``comparison`` (the numbers), the plotted data ``completion`` and ``metrics``, and
        ``claims`` (empty: a comparison makes no claim of the paper's).
    """
    names = spec.group_names
    comp = comparison(cells, names)
    atomic_write(root / "comparison.csv", stats_csv_text(comp))
    atomic_write(root / "pairwise.csv", tests_csv_text(comp))
    atomic_write(root / "comparison.json", comparison_json_text(comp))
    data: dict[str, Any] = {
        "comparison": comp,
        "completion": plot_completion_bands(cells, names, root / FIGURES[0]),
        "metrics": plot_metrics(comp, root / FIGURES[1]),
        "claims": [],
    }
    atomic_write(root / "report.md", comparison_markdown(spec, comp, n_stored, versions))
    return data
