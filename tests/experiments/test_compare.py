"""``patchsort compare``: the summary's time metrics, the comparison report on made-up trials
whose orderings are known, and a small real run end to end (resume, bad flags)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from exp_helpers import trial_bytes
from scipy import stats as sps

from patchsort.cli import main
from patchsort.control.registry import controller_names
from patchsort.experiments.comparison import (
    CellStat,
    Comparison,
    compare_spec,
    comparison,
    ranking,
)
from patchsort.experiments.grid import ExperimentSpec, Task
from patchsort.experiments.runner import run_experiment
from patchsort.experiments.store import LEGACY_FORMAT, Store
from patchsort.experiments.summary import Cell, cells, read_summary_csv, summary_csv_text
from patchsort.experiments.trial import PuckSnapshot, TrialResult
from patchsort.outputs import OutputError
from patchsort.reports.build import build_report
from patchsort.reports.compare import FIGURES, TABLES

STEPS = 1000
SEEDS = 6
#: controller -> (final completion, step at which 40 % is reached; > STEPS: never)
KNOWN = {"seeker": (85.0, 200), "proximal": (55.0, 500), "wander": (25.0, 5000)}


def curve(final: float, t40: int) -> tuple[np.ndarray, np.ndarray]:
    """Completion every 100 steps: 10 % -> 40 % at ``t40`` -> ``final`` at the end (or a
    ramp that stays below 40 % when ``t40`` is past the end)."""
    steps = np.arange(0, STEPS + 1, 100)
    if t40 > STEPS:
        return steps, np.minimum(np.interp(steps, [0, STEPS], [10.0, final]), 39.0)
    return steps, np.interp(steps, [0, t40, STEPS], [10.0, 40.0, final])


def made_up(task: Task) -> TrialResult:
    p = dict(task.params)
    final, t40 = KNOWN[p["controller"]]
    steps, comp = curve(final + task.seed + p["robots"], t40 + 10 * task.seed)
    xy = tuple((float(i), 0.0) for i in range(30))
    colour = tuple(i // 10 for i in range(30))
    lays = tuple(PuckSnapshot(s, xy, colour, (float(comp[s // 100]),))
                 for s in (0, STEPS // 2, STEPS))
    rows = tuple((float(s), float(c)) for s, c in zip(steps, comp, strict=True))
    return TrialResult(task.seed, task.config_toml, ("red", "green", "pink"),
                       ("step", "completion"), rows, lays)


def made_up_store(folder: Path) -> ExperimentSpec:
    spec = compare_spec(tuple(KNOWN), robots=(2, 3), seeds=SEEDS, steps=STEPS)
    with Store(folder).open(spec) as store:
        for task in spec.tasks():
            store.save(task, made_up(task))
    return spec


def stored_cells(folder: Path) -> list[Cell]:
    """The store's cells, read as the report reads them (without drawing its figures)."""
    store = Store(folder)
    return cells(store.load(), store.spec().group_names)


def summary_rows(folder: Path) -> dict[tuple[str, int], dict[str, str]]:
    text = summary_csv_text(stored_cells(folder), ["controller", "robots"])
    return {(r["controller"], int(r["robots"])): r for r in read_summary_csv(text)}


def stored_comparison(folder: Path) -> Comparison:
    return comparison(stored_cells(folder), ["controller", "robots"])


def twc_by_definition(steps: np.ndarray, comp: np.ndarray) -> float:
    """Analyze.java's loop, written out."""
    total = weighted = 0.0
    for s, c in zip(steps, comp, strict=True):
        weighted += s * c / 100.0
        total += s
    return weighted / total


def test_summary_gains_time_to_50_and_time_weighted_completion(tmp_path: Path) -> None:
    made_up_store(tmp_path)
    rows = summary_rows(tmp_path)
    row = rows[("seeker", 2)]
    t50, twc = [], []
    for seed in range(SEEDS):
        steps, comp = curve(85.0 + seed + 2, 200 + 10 * seed)
        t50.append(int(steps[np.argmax(comp >= 50.0)]))
        twc.append(twc_by_definition(steps, comp))
    assert float(row["t50_mean"]) == pytest.approx(np.mean(t50))
    assert float(row["t50_max"]) == max(t50) and row["t50_reached"] == str(SEEDS)
    assert float(row["twc_mean"]) == pytest.approx(np.mean(twc))
    lo, hi = sps.t.interval(0.95, SEEDS - 1, loc=np.mean(twc), scale=sps.sem(twc))
    assert (float(row["twc_ci_low"]), float(row["twc_ci_high"])) == pytest.approx((lo, hi))
    never = rows[("wander", 3)]
    assert never["t50_reached"] == "0" and never["t50_mean"] == ""


def test_legacy_trial_files_get_the_same_time_metrics(tmp_path: Path) -> None:
    """The metrics come from the logged rows, so files of the first format have them too."""
    made_up_store(tmp_path)
    before = summary_rows(tmp_path)
    for path in (tmp_path / "trials").glob("*.json"):
        data = json.loads(path.read_text())
        for k in ("sha256", "provenance"):
            data.pop(k)
        data["format"] = LEGACY_FORMAT
        path.write_text(json.dumps(data) + "\n")
    assert {t.format for t in Store(tmp_path).load()} == {LEGACY_FORMAT}
    assert summary_rows(tmp_path) == before


def test_comparison_finds_the_known_orderings(tmp_path: Path) -> None:
    made_up_store(tmp_path)
    comp = stored_comparison(tmp_path)
    want = {("seeker", "proximal"), ("seeker", "wander"), ("proximal", "wander")}
    for metric in ("final", "twc", "t40", "t50"):
        for r in (2, 3):
            sig = {(t.better, t.worse) for t in comp.tests
                   if t.metric == metric and t.robots == r and t.significant}
            assert sig == want, (metric, r)
    assert [row.controller for row in comp.ranking] == ["seeker", "proximal", "wander"]
    assert [(row.wins, row.losses) for row in comp.ranking] == [(4, 0), (2, 2), (0, 4)]
    assert comp.ranking[0].ranks == {2: 1, 3: 1}
    t40 = comp.stat("wander", 2, "t40")
    assert t40 is not None and t40.reached == 0 and t40.mean == STEPS + 100  # never: censored
    final = comp.stat("proximal", 3, "final")
    values = [55.0 + s + 3 for s in range(SEEDS)]
    assert final is not None and final.mean == pytest.approx(np.mean(values))
    lo, hi = sps.t.interval(0.95, SEEDS - 1, loc=np.mean(values), scale=sps.sem(values))
    assert (final.ci_low, final.ci_high) == pytest.approx((lo, hi))


def test_identical_controllers_are_not_ordered(tmp_path: Path) -> None:
    spec = compare_spec(("seeker", "proximal"), robots=(2,), seeds=SEEDS, steps=STEPS)
    with Store(tmp_path).open(spec) as store:
        for task in spec.tasks():  # both controllers get the seeker's trials
            p = dict(task.params)
            store.save(task, made_up(Task(task.key, (("controller", "seeker"),
                                                     ("robots", p["robots"])),
                                          task.seed, task.config_toml)))
    comp = stored_comparison(tmp_path)
    assert not any(t.significant for t in comp.tests)
    assert all(t.p == pytest.approx(0.5, abs=0.1) or t.p == 1.0 for t in comp.tests)


def test_report_files_hold_the_comparisons_numbers(tmp_path: Path) -> None:
    made_up_store(tmp_path)
    data = build_report(tmp_path)
    comp = data["comparison"]
    for name in (*FIGURES, *TABLES, "report.md", "summary.csv", "trials.csv"):
        assert (tmp_path / name).is_file(), name
    js = json.loads((tmp_path / "comparison.json").read_text())
    assert len(js["cells"]) == 3 * 2 * 4 and len(js["trials"]) == 3 * 2 * SEEDS
    assert len(js["tests"]) == 4 * 2 * 6  # metrics x robots x ordered pairs
    assert [r["controller"] for r in js["ranking"]] == ["seeker", "proximal", "wander"]
    csv_rows = (tmp_path / "comparison.csv").read_text().splitlines()
    assert csv_rows[0] == "controller,robots,metric,trials,mean,ci_low,ci_high,reached"
    band = data["completion"]["proximal"][3]
    final = comp.stat("proximal", 3, "final")
    assert final is not None
    assert band["mean"][-1] == pytest.approx(final.mean)
    assert (band["low"][-1], band["high"][-1]) == pytest.approx((final.ci_low, final.ci_high))
    assert data["metrics"]["twc"]["seeker"]["mean"] == [
        s.mean for s in comp.stats if s.controller == "seeker" and s.metric == "twc"]
    report = (tmp_path / "report.md").read_text()
    assert "# Controller comparison" in report and "Holm" in report
    assert "| 1 | seeker |" in report and "seeker > wander" in report
    assert "never (0/6)" in report  # wander never reaches 40 %


def test_a_sweep_never_resumes_into_a_comparison(tmp_path: Path) -> None:
    spec = made_up_store(tmp_path)
    sweep = ExperimentSpec(spec.base_toml, spec.axes, spec.trials, spec.seed_base)
    with pytest.raises(OutputError, match="report: stored compare, now paper"):
        run_experiment(sweep, tmp_path, workers=1, progress=False)
    assert "report" not in sweep.manifest()  # sweep and reproduce manifests as before


# ---- a real run ------------------------------------------------------------------------------
def small(out: Path, *extra: str) -> list[str]:
    return ["compare", "--controllers", "wander,proximal", "--robots", "2", "--seeds", "2",
            "--steps", "200", "--workers", "1", "--quiet", "--out", str(out), *extra]


def test_small_compare_end_to_end_and_resume(tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "c"
    assert main(small(out)) == 0
    assert "4 trials run, 0 already stored, 4 in all" in capsys.readouterr().out
    report = (out / "report.md").read_text()
    assert "`wander`, `proximal`" in report and "## Ranking" in report
    assert json.loads((out / "experiment.json").read_text())["report"] == "compare"
    first = trial_bytes(out)
    assert len(first) == 4
    assert main(small(out)) == 0
    assert "0 trials run, 4 already stored" in capsys.readouterr().out
    (out / "trials" / "proximal_r2_s1.json").unlink()
    assert main(small(out)) == 0
    assert "1 trials run, 3 already stored" in capsys.readouterr().out
    assert trial_bytes(out) == first  # the rerun trial is the same, byte for byte
    (out / "report.md").unlink()
    assert main(["report", str(out)]) == 0
    assert "2 controllers compared" in capsys.readouterr().out
    assert (out / "report.md").read_text() == report


def test_default_controllers_are_the_registry(tmp_path: Path) -> None:
    from patchsort.commands.compare import controllers

    assert controllers(None) == tuple(controller_names())
    assert {"wander", "proximal", "seeker"} <= set(controllers(None))


BAD = [
    (["--controllers", "nosuch,wander"], "--controllers: 'nosuch' is not a registered controller"),
    (["--controllers", "wander"], "--controllers: give at least two controllers"),
    (["--controllers", "wander,wander"], "--controllers: a name is repeated"),
    (["--robots", "0"], "--robots: '0' is not a whole number from 1 to 64"),
    (["--seeds", "0"], "--seeds: must be a whole number from 1 to 100000"),
    (["--steps", "x"], "--steps: must be a whole number >= 1"),
    (["--set", "robots.count=3"], "--set robots.count: set by --robots"),
    (["--set", "nosuch.field=1"], "--set"),
    (["--workers", "2", "--scheduler", "tcp://h:1"], "--workers: not used with --scheduler"),
]


@pytest.mark.parametrize(("extra", "words"), BAD)
def test_bad_compare_flags(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                           extra: list[str], words: str) -> None:
    out = tmp_path / "c"
    argv = ["compare", "--controllers", "wander,proximal", *extra, "--out", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1, err
    assert words in err
    assert not out.exists()


def test_report_kind_in_a_manifest_is_checked(tmp_path: Path) -> None:
    made_up_store(tmp_path)
    manifest = json.loads((tmp_path / "experiment.json").read_text())
    manifest["report"] = "poster"
    (tmp_path / "experiment.json").write_text(json.dumps(manifest))
    with pytest.raises(OutputError, match="report is 'poster', not one of paper, compare"):
        build_report(tmp_path)


def test_ranking_breaks_a_tie_of_mean_ranks_by_the_overall_mean() -> None:
    """a wins at 2 robots by a little, b at 3 by a lot: both have mean rank 1.5, b goes
    first; equal means share a rank."""
    def stat(c: str, r: int, mean: float) -> CellStat:
        return CellStat(c, r, "twc", 5, mean, mean - 0.01, mean + 0.01, 5)

    stats = [stat("a", 2, 0.51), stat("b", 2, 0.50), stat("a", 3, 0.40), stat("b", 3, 0.70),
             stat("c", 2, 0.50), stat("c", 3, 0.10)]
    rows = ranking(stats, [], ["a", "b", "c"], [2, 3])
    assert [(r.controller, r.mean_rank) for r in rows] == [("b", 1.5), ("a", 1.5), ("c", 2.5)]
    assert rows[2].ranks == {2: 2, 3: 3}  # c ties b at 2 robots: both rank 2
