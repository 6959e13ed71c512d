"""What every report shares: writing a figure, the setup section, number formatting.

Kept apart from the reports themselves so that each report imports only this module and
none imports another (``build`` alone knows them all).
"""

from __future__ import annotations

import io
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from patchsort.config import Config
from patchsort.experiments.grid import ExperimentSpec, value_text
from patchsort.outputs import atomic_write

#: the prefix ``provenance.version_lines`` gives the line that says a store is mixed
MIXED = "- **mixed**"


def save_figure(fig: Figure, path: Path) -> None:
    """Write a figure as a PNG, atomically (``outputs.atomic_write``); no pyplot, no global
    backend, no timestamp in the file (the same numbers give the same bytes)."""
    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, metadata={"Software": None})
    atomic_write(path, buf.getvalue())


# ---- numbers as text ------------------------------------------------------------------------
def num(v: float, digits: int = 1) -> str:
    """``v`` with ``digits`` decimals; a dash for nan (a statistic with no trials)."""
    return "–" if math.isnan(v) else f"{v:.{digits}f}"


def plus_minus(mean: float, std: float, digits: int = 1) -> str:
    """``mean ± std``; the mean alone when std is nan (one trial); a dash for no mean."""
    if math.isnan(mean):
        return "–"
    return num(mean, digits) if math.isnan(std) else f"{num(mean, digits)} ± {num(std, digits)}"


# ---- the setup section ----------------------------------------------------------------------
def shape_note(config: Config) -> str:
    """The table's shape where it is not the paper's stadium (empty for the stadium)."""
    t = config.table
    if t.shape == "stadium":
        return ""
    return f" ({t.shape.replace('_', ' ')}, corner radius {t.corner_radius:g} cm)"


def config_differences(config: Config) -> list[str]:
    """Every field where ``config`` differs from the paper's (``Config.paper()``), as
    ``\\`field\\` = value (paper: value)``, in field order."""
    return _diff(Config.paper().model_dump(mode="json"), config.model_dump(mode="json"), "")


def _diff(a: Any, b: Any, prefix: str) -> list[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            out += _diff(a.get(k), b.get(k), f"{prefix}{k}.")
        return out
    return [] if a == b else [f"`{prefix.rstrip('.')}` = {b} (paper: {a})"]


def setup_lines(spec: ExperimentSpec, n_stored: int) -> list[str]:
    """The report's setup: grid, seeds, steps, pucks, table and any departure from the
    paper's config (the paper's and the comparison's reports alike)."""
    base = spec.base
    tasks = spec.tasks()
    lines = ["- grid: " + "; ".join(f"`{a.name}` = " + ", ".join(value_text(v) for v in a.values)
                                     for a in spec.axes) if spec.axes else "- grid: none",
             f"- {spec.trials} trials per cell, seeds {spec.seed_base}..."
             f"{spec.seed_base + spec.trials - 1} (the same seeds in every cell)",
             f"- {base.experiment.steps} control steps per trial (paper: 60000); metrics "
             f"every {base.metrics.log_every} steps; half-time = step "
             f"{base.experiment.steps // 2}",
             f"- {base.pucks.count} pucks ({base.pucks.per_colour} each of "
             f"{', '.join(base.pucks.colours)}), table {base.table.size_x:g} x "
             f"{base.table.size_y:g} cm{shape_note(base)}, cluster rule "
             f"`{base.metrics.rule}`",
             f"- trials stored: {n_stored} of {len(tasks)}"]
    # every departure, the steps too (a short run says so here as well as above)
    diffs = config_differences(base)
    if diffs:
        lines.append("- differences from the paper's config: " + "; ".join(diffs))
    return lines


def mixed_note(versions: Sequence[str]) -> list[str]:
    """The warning a report opens with when its store holds trials of several patchsort
    versions (``versions``: ``provenance.version_lines``); no lines otherwise."""
    mixed = [v for v in versions if v.startswith(MIXED)]
    if not mixed:
        return []
    return ["> **This store is mixed:** " + mixed[0].removeprefix(MIXED + ": ")
            + " (see Provenance).", ""]
