"""The reproduction's report: figures 5-7, a completion plot and ``report.md``, from stored
trials alone.

``write_paper`` is what ``reports.build.build_report`` calls for a store of the paper's
kind (``reproduce`` and ``sweep``), after it has written ``trials.csv`` and ``summary.csv``.
It (re)writes ``fig5.png`` (mean +- std completion at the end vs robots),
``fig6.png`` (puck layouts at 3 robots: initial, half-time, end, every trial, each
controller), ``fig7a.png`` (minimum over the trials of each trial's peak completion vs
robots: the level every trial reached, as the paper's Fig. 7a), ``fig7b.png`` (time to
40 % vs robots), ``completion.png`` (completion over time, mean +- std band) and ``report.md``
(setup, the versions that computed the trials, claims computed from the trials, table,
figures). Every plotting function returns the numbers it drew, so tests can check them
against ``summary.csv`` rather than pixels.

Matplotlib is used through ``Figure`` and the Agg canvas directly: no pyplot, no global
backend switch.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from patchsort.config import Config
from patchsort.experiments.claims import Claim, paper_claims
from patchsort.experiments.grid import ExperimentSpec, value_text
from patchsort.experiments.store import StoredTrial
from patchsort.experiments.summary import LEVEL, SUMMARY_STATS, Cell, cell_row
from patchsort.outputs import atomic_write
from patchsort.reports.common import mixed_note, num, plus_minus, save_figure, setup_lines
from patchsort.world.state import WorldState

Series = dict[str, dict[str, list[float]]]
FIGURES = ("fig5.png", "fig6.png", "fig7a.png", "fig7b.png", "completion.png")


def _series(cell_list: list[Cell], names: Sequence[str]
            ) -> dict[str, list[tuple[int, list[float]]]]:
    """Per series label (controller and other grid values), (robots, summary row) by robots."""
    idx = list(names).index("robots")
    out: dict[str, list[tuple[int, list[float]]]] = {}
    for c in cell_list:
        out.setdefault(c.label(names), []).append((int(c.group[idx]), cell_row(c)))
    return {k: sorted(v, key=lambda p: p[0]) for k, v in out.items()}


def _col(name: str) -> int:
    return SUMMARY_STATS.index(name)


def _robot_axes(ax: Any, robots: Sequence[int], ylabel: str) -> None:
    ax.set_xlabel("robots")
    ax.set_ylabel(ylabel)
    ax.set_xticks(sorted(set(robots)))
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.figure.tight_layout()


def plot_fig5(cell_list: list[Cell], names: Sequence[str], path: Path) -> Series:
    """Mean +- std completion at the end vs robots, one line per controller."""
    fig = Figure(figsize=(5, 3.6))
    ax = fig.add_subplot()
    data: Series = {}
    for k, (label, pts) in enumerate(_series(cell_list, names).items()):
        x = [float(r) for r, _ in pts]
        mean = [row[_col("final_mean")] for _, row in pts]
        std = [row[_col("final_std")] for _, row in pts]
        ax.errorbar(np.array(x) + 0.06 * (k - 0.5), mean, yerr=np.nan_to_num(std), marker="o",
                    capsize=3, label=label)
        data[label] = {"robots": x, "mean": mean, "std": std}
    ax.set_title("Fig. 5: completion at the end (mean ± std)")
    ax.set_ylim(0, 105)
    _robot_axes(ax, [int(r) for d in data.values() for r in d["robots"]], "completion (%)")
    save_figure(fig, path)
    return data


def plot_fig7a(cell_list: list[Cell], names: Sequence[str], path: Path) -> Series:
    """Minimum over the trials of each trial's peak (highest logged) completion vs robots.

    This is the paper's Fig. 7a: the highest completion reached or exceeded in every trial,
    whether or not it was kept to the end (``peak_min`` of ``summary.csv``).
    """
    fig = Figure(figsize=(5, 3.6))
    ax = fig.add_subplot()
    data: Series = {}
    for label, pts in _series(cell_list, names).items():
        x = [float(r) for r, _ in pts]
        low = [row[_col("peak_min")] for _, row in pts]
        ax.plot(x, low, marker="s", label=label)
        data[label] = {"robots": x, "min": low}
    ax.set_title("Fig. 7a: minimum over trials of peak completion", fontsize=10)
    ax.set_ylim(0, 105)
    _robot_axes(ax, [int(r) for d in data.values() for r in d["robots"]],
                "peak completion, min over trials (%)")
    save_figure(fig, path)
    return data


def plot_fig7b(cell_list: list[Cell], names: Sequence[str], path: Path) -> Series:
    """Time to 40 % vs robots: mean +- std over the trials that reached it, and the max."""
    fig = Figure(figsize=(5, 3.6))
    ax = fig.add_subplot()
    data: Series = {}
    for k, (label, pts) in enumerate(_series(cell_list, names).items()):
        x = [float(r) for r, _ in pts]
        mean = [row[_col("t40_mean")] for _, row in pts]
        std = [row[_col("t40_std")] for _, row in pts]
        top = [row[_col("t40_max")] for _, row in pts]
        reached = [row[_col("t40_reached")] for _, row in pts]
        xs = np.array(x) + 0.06 * (k - 0.5)
        line = ax.errorbar(xs, mean, yerr=np.nan_to_num(std), marker="o", capsize=3,
                           label=f"{label} (mean ± std)")
        colour = line.lines[0].get_color()
        ax.plot(xs, top, linestyle="none", marker="v", color=colour, label=f"{label} (max)")
        for xi, yi, n, row in zip(xs, mean, reached, (r for _, r in pts), strict=True):
            if n < row[_col("trials")]:  # say how many reached it where not all did
                ax.annotate(f"{int(n)}/{int(row[_col('trials')])} reached",
                            (xi, 0.0 if math.isnan(yi) else yi), fontsize=7, color=colour)
        data[label] = {"robots": x, "mean": mean, "std": std, "max": top, "reached": reached}
    ax.set_title(f"Fig. 7b: time to {LEVEL:.0f} % completion")
    ax.set_ylim(bottom=0)
    _robot_axes(ax, [int(r) for d in data.values() for r in d["robots"]], "control steps")
    save_figure(fig, path)
    return data


def plot_completion(cell_list: list[Cell], names: Sequence[str], path: Path
                    ) -> dict[str, dict[int, dict[str, list[float]]]]:
    """Completion over time, mean with a +- std band, one panel per robot count."""
    idx = list(names).index("robots")
    robots = sorted({int(c.group[idx]) for c in cell_list})
    fig = Figure(figsize=(3.4 * len(robots), 3.2))
    axes = fig.subplots(1, len(robots), squeeze=False, sharey=True)[0]
    data: dict[str, dict[int, dict[str, list[float]]]] = {}
    for c in cell_list:
        r = int(c.group[idx])
        ax = axes[robots.index(r)]
        n = min(len(t.series[0]) for t in c.trials)
        steps = c.trials[0].series[0][:n]
        ys = np.array([t.series[1][:n] for t in c.trials])
        mean = ys.mean(axis=0)
        std = ys.std(axis=0, ddof=1) if len(ys) > 1 else np.zeros(n)
        label = c.label(names)
        (line,) = ax.plot(steps, mean, label=label)
        ax.fill_between(steps, mean - std, mean + std, alpha=0.2, color=line.get_color())
        ax.set_title(f"{r} robots")
        ax.set_xlabel("control step")
        data.setdefault(label, {})[r] = {"step": steps.tolist(), "mean": mean.tolist(),
                                         "std": std.tolist()}
    axes[0].set_ylabel("completion (%)")
    for ax in axes:
        ax.set_ylim(0, 105)
        ax.grid(alpha=0.3)
    axes[-1].legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)
    return data


def _layout_image(trial: StoredTrial, which: int, config: Config) -> np.ndarray:
    """The table with the stored pucks and no robots."""
    from patchsort.draw.world import draw_world

    lay = trial.result.layouts[which]
    state = WorldState(step=lay.step, puck_xy=np.array(lay.puck_xy, dtype=float).reshape(-1, 2),
                       puck_colour=np.array(lay.puck_colour, dtype=np.int64),
                       robot_xy=np.zeros((0, 2)), robot_heading=np.zeros(0),
                       colours=tuple(trial.result.colours))
    return draw_world(state, config, scale=2.0, label_robots=False)


def plot_fig6(trials: list[StoredTrial], names: Sequence[str], path: Path,
              robots: int = 3) -> dict[str, Any]:
    """Puck layouts at ``robots`` robots (or the nearest count run): one row per trial seed,
    columns initial / half-time / end for each series (controller)."""
    counts = sorted({int(t.params["robots"]) for t in trials})
    r = min(counts, key=lambda n: (abs(n - robots), n))
    chosen = [t for t in trials if int(t.params["robots"]) == r]
    labels: list[str] = []
    for t in chosen:
        lab = Cell(tuple(t.params[n] for n in names), ()).label(names)
        if lab not in labels:
            labels.append(lab)
    labels = labels[:4]
    seeds = sorted({t.result.seed for t in chosen})
    grid = {(Cell(tuple(t.params[n] for n in names), ()).label(names), t.result.seed): t
            for t in chosen}
    ncol = 3 * len(labels)
    fig = Figure(figsize=(1.9 * ncol, 1.3 * len(seeds) + 0.6))
    axes = fig.subplots(len(seeds), ncol, squeeze=False)
    panels: list[list[str | None]] = []
    columns = []
    for j, lab in enumerate(labels):
        for w, word in enumerate(("initial", "half-time", "end")):
            columns.append(f"{lab} {word}")
            axes[0][3 * j + w].set_title(f"{lab}\n{word}", fontsize=7)
    for i, seed in enumerate(seeds):
        row: list[str | None] = []
        for j, lab in enumerate(labels):
            found = grid.get((lab, seed))
            for w in range(3):
                ax = axes[i][3 * j + w]
                ax.set_xticks([])
                ax.set_yticks([])
                if found is None:
                    row.append(None)
                    continue
                config = Config.from_toml(found.result.config_toml)
                ax.imshow(_layout_image(found, w, config), interpolation="nearest")
                row.append(f"{found.key}@{found.result.layouts[w].step}")
        axes[i][0].set_ylabel(f"seed {seed}", fontsize=7)
        panels.append(row)
    fig.suptitle(f"Fig. 6: puck layouts, {r} robots", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path)
    return {"robots": r, "columns": columns, "seeds": seeds, "panels": panels}


# ---- report.md -------------------------------------------------------------------------
def report_markdown(spec: ExperimentSpec, cell_list: list[Cell], names: Sequence[str],
                    claims: list[Claim], n_stored: int,
                    versions: Sequence[str] = ()) -> str:
    """The text of ``report.md`` (deterministic: no times, no hosts).

    ``versions`` are the provenance lines (``provenance.version_lines``): which patchsort
    versions and environments computed the trials; a mixed store is said so at the top."""
    out = ["# Accelerated patch sorting: reproduction report", "",
           "Computed by `patchsort report` from the trial files in `trials/` alone.", "",
           *mixed_note(versions)]
    out += ["## Setup", "", *setup_lines(spec, n_stored), ""]
    if versions:
        out += ["## Provenance", "", "The software that computed the stored trials (each trial "
                "file's provenance block; `patchsort verify` checks the files):", "",
                *versions, ""]
    out += ["## The paper's claims", "",
           "| # | claim | this run | evidence | significance |", "|---|---|---|---|---|"]
    for i, claim in enumerate(claims, 1):
        verdict = f"**{claim.verdict}**" if claim.verdict != "not tested" else claim.verdict
        out.append(f"| {i} | {claim.text} | {verdict} | {claim.evidence} | {claim.test} |")
    out += ["", "Verdicts follow the paper's wording: a comparison is reproduced when it holds "
            "at every robot count; for claim 3 (\"much sooner\") it must also be significant "
            "over all robot counts pooled (one-sided Mann-Whitney U, p < 0.05). A trial that "
            f"never reached {LEVEL:.0f} % counts as reaching it one log interval after the end. "
            "Claim 2 and Fig. 7a use each trial's peak completion (its highest logged value, "
            "kept to the end or not) and take the minimum over the trials: the highest level "
            "every trial reached, as the paper does; claim 4 likewise counts 100 % reached at "
            "any logged step.",
            "", "## Results per cell", "",
            "| " + " | ".join(names) + " | trials | end (mean ± std) | end min | end max | "
            "end 95 % CI | half-time (mean ± std) | peak min | time to 40 % (mean ± std) | "
            "reached 40 % | reached 100 % | time to 50 % (mean ± std) | reached 50 % | "
            "time-weighted completion (mean ± std) |",
            "|" + "---|" * (len(names) + 13)]
    for c in cell_list:
        row = cell_row(c)
        v = dict(zip(SUMMARY_STATS, row, strict=True))
        out.append("| " + " | ".join(value_text(g) for g in c.group)
                   + f" | {int(v['trials'])} | {plus_minus(v['final_mean'], v['final_std'])} | "
                   f"{num(v['final_min'])} | {num(v['final_max'])} | "
                   f"[{num(v['final_ci_low'])}, {num(v['final_ci_high'])}] | "
                   f"{plus_minus(v['half_mean'], v['half_std'])} | {num(v['peak_min'])} | "
                   f"{plus_minus(v['t40_mean'], v['t40_std'], 0)} | {int(v['t40_reached'])} | "
                   f"{int(v['reached_100'])} | {plus_minus(v['t50_mean'], v['t50_std'], 0)} | "
                   f"{int(v['t50_reached'])} | {plus_minus(v['twc_mean'], v['twc_std'], 3)} |")
    out += ["", "Completion in %; std is the sample standard deviation over trials; \"end\" is "
            "completion at the last step; \"peak min\" is the lowest over the trials of each "
            "trial's highest logged completion (Fig. 7a); times in "
            "control steps, over the trials that reached the level (50 % is the level the "
            "authors' code times, Analyze.java); time-weighted completion is that code's "
            "sum of step x completion over the sum of steps, a fraction. Full numbers: "
            "`summary.csv`; every logged row: `trials.csv`.", "", "## Figures", "",
            "![Fig. 5](fig5.png)", "", "![Fig. 6](fig6.png)", "",
            "![Fig. 7a: minimum over trials of peak completion](fig7a.png)", "",
            "![Fig. 7b](fig7b.png)", "", "![Completion over time](completion.png)", ""]
    return "\n".join(out)


def write_paper(root: Path, spec: ExperimentSpec, trials: list[StoredTrial],
                cell_list: list[Cell], versions: Sequence[str] = ()) -> dict[str, Any]:
    """Write figures 5-7, the completion plot and ``report.md`` of a paper-kind store.

    Returns:
        The plotted data per figure (``fig5``, ``fig6``, ``fig7a``, ``fig7b``,
        ``completion``) and the computed ``claims``.
    """
    names = spec.group_names
    data: dict[str, Any] = {
        "fig5": plot_fig5(cell_list, names, root / "fig5.png"),
        "fig6": plot_fig6(trials, names, root / "fig6.png"),
        "fig7a": plot_fig7a(cell_list, names, root / "fig7a.png"),
        "fig7b": plot_fig7b(cell_list, names, root / "fig7b.png"),
        "completion": plot_completion(cell_list, names, root / "completion.png"),
    }
    claims = paper_claims(cell_list, names)
    atomic_write(root / "report.md",
                 report_markdown(spec, cell_list, names, claims, len(trials), versions))
    data["claims"] = claims
    return data
