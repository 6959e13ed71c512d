"""The stability benchmark's report: its two tables, ``stability.json`` and ``report.md``.

``write_stability`` is what ``reports.build.build_report`` calls for a store whose manifest
says ``report = "stability"`` (after it has written ``trials.csv`` and ``summary.csv``).
The numbers are ``experiments.stability.summarise``'s, from the stored trials alone;
``patchsort bench --stability`` prints the same tables after a run.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from patchsort.experiments.grid import ExperimentSpec
from patchsort.experiments.stability import summarise, summary_json_text
from patchsort.experiments.store import StoredTrial
from patchsort.outputs import atomic_write
from patchsort.reports.common import mixed_note

TABLES = ("stability.json",)


def format_tables(summary: dict[str, Any]) -> str:
    """The completion table and the damage table, as Markdown."""
    plan = summary["plan"]
    first = plan["seed_base"]
    lines = [f"stability from the {plan['layout']} layout: {plan['robots']} robots, "
             f"{plan['steps']:,} steps, seeds {first}-{first + plan['seeds'] - 1}, robots "
             f"placed {plan['placement']}"
             + (f", --set {plan['sets']}" if plan["sets"] else ""), "",
             f"| controller | completion at step {plan['steps']:,}: mean | min | max | "
             "start (mean) | seeds where random placement puts a robot by a puck |",
             "|---|---|---|---|---|---|"]
    for c, s in summary["controllers"].items():
        comp = s["completion"]
        near = sum(1 for k in s["spawn_near_pucks"] if k)
        lines.append(f"| {c} | {comp['mean']:.1f} % | {comp['min']:.1f} % | "
                     f"{comp['max']:.1f} % | {np.mean(s['start_completion']):.1f} % | "
                     f"{near} of {len(s['spawn_near_pucks'])} |")
    lines += ["", "episodes that end holding a puck which, at their start, the robot did not "
              "hold and which sat in a cluster of >= 2", "",
              "| controller | episode | episodes | mean steps | took a cluster puck | share "
              "| pucks taken |", "|---|---|---|---|---|---|---|"]
    for c, s in summary["controllers"].items():
        for kind, t in s["damage"].items():
            mean = t["steps"] / t["episodes"] if t["episodes"] else 0.0
            lines.append(f"| {c} | {kind} | {t['episodes']:,} | {mean:.1f} | {t['took']:,} | "
                         f"{100 * t['share']:.1f} % | {t['pucks']:,} |")
    return "\n".join(lines)


def stability_markdown(summary: dict[str, Any], versions: Sequence[str] = ()) -> str:
    """The text of a stability store's ``report.md`` (deterministic: no times, no hosts)."""
    out = ["# Stability: does a sorted table stay sorted?", "",
           "Computed by `patchsort report` from the trial files in `trials/` alone "
           f"({summary['trials_stored']} of {summary['trials_total']} trials stored); "
           "`patchsort bench --stability` runs them.", "", *mixed_note(versions)]
    if versions:
        out += ["## Provenance", "", *versions, ""]
    out += ["## Completion and damage", "", format_tables(summary), "",
            "An episode is a maximal run of control steps in which one behaviour kind is in "
            "control of one robot (colour-back-up split into its deposit and turning cycles); "
            "it takes a cluster puck when at its end the robot holds a puck that at its start "
            "it did not hold and that sat in a cluster of at least two "
            "(`patchsort.experiments.damage`). Robots placed `clear` start clear of the "
            "pucks, seeded (`patchsort.experiments.placement`). Every number, per seed too: "
            "`stability.json`; completion over time: `summary.csv`, `trials.csv`.", ""]
    return "\n".join(out)


def write_stability(root: Path, spec: ExperimentSpec, trials: Sequence[StoredTrial],
                    versions: Sequence[str] = ()) -> dict[str, Any]:
    """Write ``stability.json`` and ``report.md`` into ``root``.

    Returns:
        ``stability`` (the summary), ``tables`` (the Markdown tables) and ``claims`` (empty:
        the benchmark makes no claim of the paper's).
    """
    summary = summarise(spec, trials)
    atomic_write(root / TABLES[0], summary_json_text(summary))
    atomic_write(root / "report.md", stability_markdown(summary, versions))
    return {"stability": summary, "tables": format_tables(summary), "claims": []}
