"""A training run's folder (``patchsort.env.training``): a fresh run writes its settings,
a rerun with them continues from the last checkpoint and cuts the curve there, other
settings or a foreign folder are refused with nothing written; the curve plots."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from patchsort.env.training import (
    CURVE_COLUMNS,
    RunError,
    append_curve,
    open_run,
    plot_curve,
    read_curve,
)

SETTINGS = {"robots": 3, "seed": 0, "reward": "completion_delta"}


def row(steps: int, wall: float, episodes: int = 1) -> dict[str, float]:
    return {"agent_steps": steps, "wall_s": wall, "episodes": episodes,
            "mean_return": 0.01 * steps, "mean_completion": 15.0, "fps": 400.0}


def snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def test_a_fresh_run_writes_its_settings_and_an_empty_curve(tmp_path: Path) -> None:
    run = open_run(tmp_path / "r", SETTINGS, resume=False)
    assert (run.resume_from, run.steps, run.wall) == (None, 0, 0.0)
    assert json.loads((tmp_path / "r" / "settings.json").read_text()) == {"settings": SETTINGS}
    assert run.checkpoints.is_dir() and read_curve(run.curve) == []
    assert run.curve.read_text().strip() == ",".join(CURVE_COLUMNS)


def test_a_rerun_continues_from_the_last_checkpoint_and_cuts_the_curve_there(
        tmp_path: Path) -> None:
    run = open_run(tmp_path / "r", SETTINGS, resume=False)
    for steps, wall in [(100, 1.0), (200, 2.0), (300, 3.5), (400, 4.0)]:
        append_curve(run.curve, row(steps, wall))
    with run.curve.open("a") as f:
        f.write("500,5.")  # a row cut by the kill
    for steps in (100, 300):
        (run.checkpoints / f"step_{steps}.zip").write_bytes(b"zip")
    (run.checkpoints / "partial_400.zip").write_bytes(b"half")  # a save the kill cut
    again = open_run(tmp_path / "r", dict(SETTINGS), resume=True)
    assert again.resume_from == run.checkpoints / "step_300.zip"
    assert (again.steps, again.wall) == (300, 3.5)
    assert [r["agent_steps"] for r in read_curve(again.curve)] == [100, 200, 300]
    assert read_curve(again.curve)[1] == pytest.approx(row(200, 2.0))


def test_other_settings_a_foreign_folder_and_nothing_to_resume_are_refused(
        tmp_path: Path) -> None:
    run = open_run(tmp_path / "r", SETTINGS, resume=False)
    append_curve(run.curve, row(100, 1.0))
    before = snapshot(tmp_path / "r")
    with pytest.raises(RunError, match=r"^--out: .* other settings \(reward: "
                                       r"'completion_delta' there, 'shaped' now\)"):
        open_run(tmp_path / "r", {**SETTINGS, "reward": "shaped"}, resume=False)
    with pytest.raises(RunError, match="^--resume: .* no checkpoint"):
        open_run(tmp_path / "r", SETTINGS, resume=True)
    assert snapshot(tmp_path / "r") == before
    foreign = tmp_path / "f"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("mine")
    with pytest.raises(RunError, match="^--out: .* without settings.json"):
        open_run(foreign, SETTINGS, resume=False)
    assert snapshot(foreign) == {"notes.txt": b"mine"}


def test_the_curve_plots_the_rollouts_where_episodes_ended(tmp_path: Path) -> None:
    run = open_run(tmp_path / "r", SETTINGS, resume=False)
    for steps in range(100, 600, 100):
        append_curve(run.curve, row(steps, steps / 100, episodes=steps // 200))
    png = plot_curve(run.out)
    assert png == run.out / "curve.png" and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
