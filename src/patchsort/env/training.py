"""A training run's folder: its settings, checkpoints and learning curve (no torch here).

``examples/train_ppo.py --out DIR`` keeps everything of a run in DIR::

    DIR/settings.json            what the run is (RunSettings), checked when it is rerun
    DIR/checkpoints/step_N.zip   the model after N agent-steps (SB3 zip), every few rollouts
    DIR/curve.csv                one row per rollout: CURVE_COLUMNS
    DIR/model.zip                the final model (the controller "sb3:DIR/model.zip")
    DIR/curve.png                the plotted curve (``plot_curve``)

Rerunning on DIR with the same settings continues from its last checkpoint (``open_run``);
other settings are refused before anything is written. The curve's rows past that
checkpoint are dropped when the run continues: they came from training whose weights the
kill lost, and the steps are trained again, so the curve stays one line in agent-steps.
Its wall clock continues from the kept rows' last value.
"""

from __future__ import annotations

import csv
import json
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

CURVE_COLUMNS = ("agent_steps", "wall_s", "episodes", "mean_return", "mean_completion", "fps")
CHECKPOINT = re.compile(r"step_(\d+)\.zip")


class RunError(ValueError):
    """A training folder that cannot take this run (one line, naming ``--out``)."""


@dataclass(frozen=True)
class Run:
    """An opened training folder.

    Attributes:
        out: the folder.
        resume_from: the checkpoint to continue from, None for a fresh start.
        steps: agent-steps done at that checkpoint (0 fresh).
        wall: the curve's wall clock at that checkpoint, s (0 fresh).
    """

    out: Path
    resume_from: Path | None
    steps: int
    wall: float

    @property
    def checkpoints(self) -> Path:
        return self.out / "checkpoints"

    @property
    def curve(self) -> Path:
        return self.out / "curve.csv"

    @property
    def model(self) -> Path:
        return self.out / "model.zip"


def checkpoints_of(out: Path) -> list[tuple[int, Path]]:
    """The checkpoints in ``out/checkpoints``, by agent-steps."""
    folder = out / "checkpoints"
    found = [(int(m.group(1)), p) for p in folder.glob("step_*.zip")
             if (m := CHECKPOINT.fullmatch(p.name))] if folder.is_dir() else []
    return sorted(found)


def open_run(out: Path, settings: dict[str, Any], resume: bool) -> Run:
    """Open ``out`` for a run of ``settings`` (JSON values): a new folder, or the same run
    continued from its last checkpoint.

    Raises:
        RunError: ``out`` holds a run of other settings, or a file that is not a run's;
            ``resume`` asked and nothing to resume. Nothing is written then.
    """
    file = out / "settings.json"
    if out.exists() and not out.is_dir():
        raise RunError(f"--out: {out} is a file, not a training folder")
    if file.is_file():
        try:
            old = json.loads(file.read_text())["settings"]
        except (ValueError, KeyError, TypeError) as err:
            raise RunError(f"--out: {file} is not a training run's settings ({err})") from err
        changed = sorted(k for k in settings.keys() | old.keys() if old.get(k) != settings.get(k))
        if changed:
            k = changed[0]
            raise RunError(f"--out: {out} holds a run with other settings ({k}: "
                           f"{old.get(k)!r} there, {settings.get(k)!r} now); rerun with "
                           f"its settings or choose another --out")
    elif out.is_dir() and any(out.iterdir()):
        raise RunError(f"--out: {out} is a non-empty folder without settings.json, not a "
                       f"training run's; choose another --out")
    found = checkpoints_of(out)
    if resume and not found:
        raise RunError(f"--resume: {out} has no checkpoint to resume from")
    out.mkdir(parents=True, exist_ok=True)
    (out / "checkpoints").mkdir(exist_ok=True)
    if not file.is_file():
        file.write_text(json.dumps({"settings": settings}, indent=2, sort_keys=True) + "\n")
    steps, path = found[-1] if found else (0, None)
    wall = cut_curve(out / "curve.csv", steps)
    return Run(out, path, steps, wall)


def read_curve(path: Path) -> list[dict[str, float]]:
    """The rows of a curve file (a last line cut by a kill is skipped); NaN where blank."""
    if not path.is_file():
        return []
    rows = []
    with path.open(newline="") as f:
        for row in csv.DictReader(f):
            try:
                rows.append({c: float(row[c]) if row[c] != "" else math.nan
                             for c in CURVE_COLUMNS})
            except (KeyError, TypeError, ValueError):
                continue
    return rows


def cut_curve(path: Path, steps: int) -> float:
    """Keep the curve's rows up to ``steps`` agent-steps (rewritten whole, then swapped in);
    the wall clock of the last kept row (0 if none)."""
    kept = [r for r in read_curve(path) if r["agent_steps"] <= steps]
    tmp = path.with_suffix(".csv.tmp")
    with tmp.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(CURVE_COLUMNS)
        w.writerows([_cell(r[c]) for c in CURVE_COLUMNS] for r in kept)
    os.replace(tmp, path)
    return kept[-1]["wall_s"] if kept else 0.0


def append_curve(path: Path, row: dict[str, float]) -> None:
    """Add one row (the file has its header: ``open_run`` wrote it)."""
    with path.open("a", newline="") as f:
        csv.writer(f).writerow([_cell(row[c]) for c in CURVE_COLUMNS])


def _cell(value: float) -> str:
    if math.isnan(value):
        return ""
    return str(int(value)) if float(value).is_integer() else f"{value:.6g}"


def plot_curve(out: Path) -> Path:
    """``out/curve.png``: mean episode return per agent and mean completion at episode end
    against agent-steps, from ``out/curve.csv`` (matplotlib, no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [r for r in read_curve(out / "curve.csv") if r["episodes"] > 0]
    x = [r["agent_steps"] for r in rows]
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(6, 5))
    top.plot(x, [r["mean_return"] for r in rows], marker=".")
    top.set_ylabel("mean episode return\nper agent")
    bottom.plot(x, [r["mean_completion"] for r in rows], marker=".", color="tab:green")
    bottom.set_ylabel("completion at\nepisode end (%)")
    bottom.set_xlabel("agent-steps")
    top.set_title(out.name)
    fig.tight_layout()
    target = out / "curve.png"
    fig.savefig(target, dpi=100)
    plt.close(fig)
    return target
