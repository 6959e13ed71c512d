"""Figures exist, are PNGs, and plot exactly summary.csv; the claims are computed."""

from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from exp_helpers import tiny_spec

from patchsort.experiments.grid import ExperimentSpec, Task
from patchsort.experiments.paper import Preset, paper_spec
from patchsort.experiments.runner import run_experiment
from patchsort.experiments.store import Store
from patchsort.experiments.summary import read_summary_csv
from patchsort.experiments.trial import PuckSnapshot, TrialResult
from patchsort.reports.build import build_report
from patchsort.reports.paper import FIGURES

PNG = b"\x89PNG\r\n\x1a\n"
STEPS = 1000


def synthetic(task: Task, final: float, t40: int, peak: float | None = None) -> TrialResult:
    """A made-up trial: completion ramps 10 % -> 40 % at step ``t40`` -> ``final`` at the end
    (touching ``peak`` at half-time if given)."""
    steps = np.arange(0, STEPS + 1, 100)
    comp = np.interp(steps, [0, max(t40, 1), STEPS], [10.0, 40.0, final])
    if t40 > STEPS:  # never reaches 40 %
        comp = np.minimum(np.interp(steps, [0, STEPS], [10.0, final]), 39.0)
    if peak is not None:
        comp[len(steps) // 2] = peak
    rng = np.random.default_rng(task.seed)
    xy = tuple((float(x), float(y)) for x, y in rng.uniform(-50, 50, (30, 2)))
    colour = tuple(i // 10 for i in range(30))
    lays = tuple(PuckSnapshot(s, xy, colour, (float(comp[s // 100]),))
                 for s in (0, STEPS // 2, STEPS))
    rows = tuple((float(s), float(c)) for s, c in zip(steps, comp, strict=True))
    return TrialResult(task.seed, task.config_toml, ("red", "green", "pink"),
                       ("step", "completion"), rows, lays)


PAPERLIKE = {  # (controller, robots) -> (final completion, step reaching 40 %)
    ("seeker", 2): (80, 200), ("seeker", 3): (85, 200), ("seeker", 4): (95, 200),
    ("seeker", 5): (88, 300), ("proximal", 2): (50, 700), ("proximal", 3): (62, 600),
    ("proximal", 4): (55, 700), ("proximal", 5): (52, 800),
}


def write_synthetic(folder: Path, table: dict[tuple[str, int], tuple[float, int]],
                    hundred: set[tuple[str, int, int]],
                    peaks: dict[tuple[str, int], float] | None = None) -> ExperimentSpec:
    """Every trial of ``table``; ``hundred`` (controller, robots, seed) touch 100 % at
    half-time, the other trials of a ``peaks`` cell touch that value there."""
    spec = paper_spec(Preset(("proximal", "seeker"), (2, 3, 4, 5), trials=5, steps=STEPS))
    with Store(folder).open(spec) as store:
        for task in spec.tasks():
            p = dict(task.params)
            final, t40 = table[(p["controller"], p["robots"])]
            peak = (peaks or {}).get((p["controller"], p["robots"]))
            if (p["controller"], p["robots"], task.seed) in hundred:
                peak = 100.0
            store.save(task, synthetic(task, final + task.seed, t40 + 10 * task.seed, peak))
    return spec


def verdicts(report: str) -> list[str]:
    return re.findall(r"^\| \d \| [^|]+ \| \**([a-z ]+?)\** \|", report, re.M)


def test_claims_hold_on_paperlike_results(tmp_path: Path) -> None:
    write_synthetic(tmp_path, PAPERLIKE, {("seeker", 3, 1), ("seeker", 3, 3)})
    data = build_report(tmp_path)
    assert [c.verdict for c in data["claims"]] == ["reproduced"] * 6
    assert verdicts((tmp_path / "report.md").read_text()) == ["reproduced"] * 6
    mean = data["claims"][0]
    assert "2 robots: 82.0 % vs 52.0 %" in mean.evidence
    assert "p=0.00397" in mean.test  # 5 vs 5, all apart: the smallest one-sided p, 1/252


def test_claims_fail_where_results_disagree(tmp_path: Path) -> None:
    table = dict(PAPERLIKE)
    table[("seeker", 2)] = (45, 200)      # SEEKER worse at 2 robots: claims 1 and 2 fail
    table[("seeker", 5)] = (96, 900)      # later than PROXIMAL at 5, peak moves: 3 and 5
    table[("proximal", 4)] = (70, 2000)   # never reaches 40 %: claim 6 fails
    write_synthetic(tmp_path, table, {("proximal", 3, 0)})  # PROXIMAL reaches 100 %: claim 4
    report = (build_report(tmp_path), (tmp_path / "report.md").read_text())[1]
    assert verdicts(report) == ["not reproduced"] * 6
    assert "PROXIMAL 1 of 5 trials" in report
    assert "SEEKER peaks at 5" in report and "PROXIMAL peaks at 3" in report
    assert "5 robots: 980 vs 880 steps (0.9x)" in report


def test_fig7a_and_claim2_take_the_minimum_of_peaks_not_of_end_values(tmp_path: Path) -> None:
    """SEEKER ends below PROXIMAL everywhere but every SEEKER trial peaked at 90 % (or 100 %)
    at half-time: by the paper's statistic (lowest peak) SEEKER is higher, by end values not."""
    table = dict(PAPERLIKE)
    for r in (2, 3, 4, 5):
        table[("seeker", r)] = (45, 200)  # ends 45..49 %, below every PROXIMAL end (50..)
    write_synthetic(tmp_path, table, {("seeker", 3, 1)},
                    {("seeker", r): 90.0 for r in (2, 3, 4, 5)})
    data = build_report(tmp_path)
    rows = {(r["controller"], int(r["robots"])): r
            for r in read_summary_csv((tmp_path / "summary.csv").read_text())}
    assert [_f(rows[("seeker", r)]["peak_min"]) for r in (2, 3, 4, 5)] == [90.0] * 4
    assert [_f(rows[("seeker", r)]["final_min"]) for r in (2, 3, 4, 5)] == [45.0] * 4
    assert [_f(rows[("seeker", 3)][k]) for k in ("peak_max", "reached_100")] == [100.0, 1.0]
    assert data["fig7a"]["seeker"]["min"] == [90.0] * 4
    assert data["fig7a"]["proximal"]["min"] == [50.0, 62.0, 55.0, 52.0]  # no dip: peak = end
    claims = {c.name: c for c in data["claims"]}
    assert claims["mean"].verdict == "not reproduced"
    assert claims["min"].verdict == "reproduced"
    assert "2 robots: 90.0 % vs 50.0 %" in claims["min"].evidence
    assert claims["hundred"].verdict == "reproduced"  # 100 % at half-time, 46 % at the end
    assert "SEEKER 1 of 5" in claims["hundred"].evidence
    report = (tmp_path / "report.md").read_text()
    assert "peak min" in report and "highest logged completion" in report
    assert verdicts(report)[:2] == ["not reproduced", "reproduced"]


def test_claims_not_tested_without_both_controllers(tmp_path: Path) -> None:
    run_experiment(tiny_spec(steps=200), tmp_path, workers=1, progress=False)
    build_report(tmp_path)
    assert verdicts((tmp_path / "report.md").read_text()) == ["not tested"] * 6


def _f(text: str) -> float:
    return math.nan if text == "" else float(text)


def _same(a: list[float], b: list[float]) -> bool:
    return len(a) == len(b) and all(
        (math.isnan(x) and math.isnan(y)) or math.isclose(x, y, rel_tol=1e-9)
        for x, y in zip(a, b, strict=True))


def test_figures_plot_the_summary(tmp_path: Path) -> None:
    write_synthetic(tmp_path, PAPERLIKE, set())
    data = build_report(tmp_path)
    for name in FIGURES:
        blob = (tmp_path / name).read_bytes()
        assert blob.startswith(PNG) and len(blob) > 5000, name
    rows = read_summary_csv((tmp_path / "summary.csv").read_text())
    assert len(rows) == 8
    for ctrl in ("proximal", "seeker"):
        mine = sorted((r for r in rows if r["controller"] == ctrl), key=lambda r: int(r["robots"]))
        col = {k: [_f(r[k]) for r in mine] for k in mine[0] if k != "controller"}
        assert data["fig5"][ctrl]["robots"] == [2.0, 3.0, 4.0, 5.0] == col["robots"]
        assert _same(data["fig5"][ctrl]["mean"], col["final_mean"])
        assert _same(data["fig5"][ctrl]["std"], col["final_std"])
        assert _same(data["fig7a"][ctrl]["min"], col["peak_min"])
        for key, column in (("mean", "t40_mean"), ("std", "t40_std"), ("max", "t40_max"),
                            ("reached", "t40_reached")):
            assert _same(data["fig7b"][ctrl][key], col[column]), key
        for low, mean, high in zip(col["final_ci_low"], col["final_mean"], col["final_ci_high"],
                                   strict=True):  # 5 trials, final + seed: std = sqrt(2.5)
            assert math.isclose(high - mean, mean - low)
            assert math.isclose(high - mean, 2.776445105 * math.sqrt(2.5 / 5), rel_tol=1e-8)
        ends = [data["completion"][ctrl][r]["mean"][-1] for r in (2, 3, 4, 5)]
        assert _same(ends, col["final_mean"])
        halves = [data["completion"][ctrl][r]["mean"][5] for r in (2, 3, 4, 5)]
        assert _same(halves, col["half_mean"])
    fig6 = data["fig6"]
    assert fig6["robots"] == 3 and fig6["seeds"] == [0, 1, 2, 3, 4]
    assert fig6["columns"][:3] == ["proximal initial", "proximal half-time", "proximal end"]
    assert fig6["panels"][2][3:] == ["seeker_r3_s2@0", "seeker_r3_s2@500", "seeker_r3_s2@1000"]


def test_report_command_rebuilds_from_trials_alone(tmp_path: Path) -> None:
    out = tmp_path / "r"
    run_experiment(tiny_spec(steps=300), out, workers=1, progress=False)
    build_report(out)
    before = {n: (out / n).read_bytes() for n in ("trials.csv", "summary.csv", "report.md")}
    for name in (*before, *FIGURES):
        (out / name).unlink()
    res = subprocess.run([sys.executable, "-m", "patchsort.cli", "report", str(out)],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert {n: (out / n).read_bytes() for n in before} == before
    assert all((out / n).read_bytes().startswith(PNG) for n in FIGURES)


@pytest.mark.parametrize("make", ["missing", "empty"])
def test_report_of_a_folder_without_trials_is_one_line(tmp_path: Path, make: str) -> None:
    folder = tmp_path / "x"
    if make == "empty":
        with Store(folder).open(tiny_spec()):
            pass
    res = subprocess.run([sys.executable, "-m", "patchsort.cli", "report", str(folder)],
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 2 and res.stderr.count("\n") == 1, res.stderr
