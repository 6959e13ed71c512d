"""The stability benchmark as an experiment of the engine: robots placed clear of the sorted
clusters, the figures of the benchmark before it joined the engine for the same seeds,
trial files independent of the backend, a store that resumes, tables and JSON written, and
bad flags one line with exit status 2."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from patchsort.cli import main
from patchsort.config import Config
from patchsort.experiments.damage import KINDS
from patchsort.experiments.grid import ExperimentSpec
from patchsort.experiments.integrity import verify_store
from patchsort.experiments.placement import clear_robot_poses, near_pucks, placed
from patchsort.experiments.runner import run_experiment
from patchsort.experiments.stability import StabilityPlan, summarise
from patchsort.experiments.store import Store, deterministic_text
from patchsort.experiments.trial import run_trial
from patchsort.outputs import OutputError
from patchsort.reports.build import build_report
from patchsort.world.arena import wall_distance
from patchsort.world.bodies import RobotGeometry

WANDER = StabilityPlan(controllers=("wander",), seeds=2, steps=40)


def run(spec: ExperimentSpec, out: Path, **options: Any) -> dict[str, Any]:
    """Run ``spec`` into ``out`` quietly (serially unless told) and read its summary."""
    run_experiment(spec, out, progress=False, **{"workers": 1, **options})
    return summarise(spec, Store(out).load())


def trial_bytes(folder: Path) -> dict[str, str]:
    """The store's trial files without their provenance: what the same seeds repeat."""
    return {p.name: deterministic_text(p.read_text())
            for p in sorted((folder / "trials").glob("*.json"))}


def test_clear_placement_keeps_robots_off_the_pucks_and_inside() -> None:
    config = StabilityPlan(robots=5).base()
    for seed in range(5):
        poses = clear_robot_poses(config, seed)
        assert poses == clear_robot_poses(config, seed)  # seeded
        xy = np.array([p[:2] for p in poses])
        assert near_pucks(config, xy, clearance=1.9) == 0
        extent = RobotGeometry.from_config(config).extent
        assert (wall_distance(config.table, xy[:, 0], xy[:, 1]) >= extent).all()
    clear = placed(config, 3, "clear")
    assert clear.layout.robots is not None and len(clear.layout.robots) == 5
    assert placed(config, 3, "random").layout.robots is None


def test_the_benchmark_is_a_spec_of_the_engine() -> None:
    spec = StabilityPlan(controllers=("wander", "seeker"), seeds=3, seed_base=5).spec()
    manifest = spec.manifest()
    assert (manifest["report"], manifest["placement"], manifest["damage"]) == (
        "stability", "clear", True)
    assert ExperimentSpec.from_manifest(manifest) == spec
    tasks = spec.tasks()
    assert [t.key for t in tasks] == [f"{c}_r3_s{s}" for c in ("wander", "seeker")
                                      for s in (5, 6, 7)]
    assert all(t.damage for t in tasks)
    # the seed's clear poses are in the task's config: the stored config repeats the trial
    first = tasks[0].config()
    assert first.layout.robots == [tuple(p) for p in clear_robot_poses(first, 5)]
    assert tasks[0].config_toml == tasks[3].config_toml.replace('"seeker"', '"wander"')
    # every other experiment's manifest is as it was: no placement, no damage members
    plain = ExperimentSpec(base_toml=spec.base_toml, axes=spec.axes, trials=3)
    assert not {"placement", "damage", "report"} & set(plain.manifest())


@pytest.mark.parametrize(("placement", "ends", "took"), [
    ("clear", [86.66666666666667, 93.33333333333333], [1, 1]),
    ("random", [76.66666666666667, 76.66666666666667], [3, 2]),
])
def test_the_figures_of_the_benchmark_before_it_joined_the_engine(
        tmp_path: Path, placement: str, ends: list[float], took: list[int]) -> None:
    """The numbers ``patchsort bench --stability`` gave for these seeds when it had its own
    process pool (measured on 3a729fa, with the broadphase of then, Chipmunk's tree): the
    same trials, bit for bit."""
    plan = StabilityPlan(controllers=("wander",), seeds=2, steps=300, placement=placement,
                         sets={"physics.broadphase": "tree"})
    wander = run(plan.spec(), tmp_path)["controllers"]["wander"]
    assert wander["completion"]["per_seed"] == ends
    assert wander["start_completion"] == [100.0, 100.0]
    assert wander["spawn_near_pucks"] == [1, 2]
    per_seed = [{k: [t["episodes"], t["steps"], t["took"], t["pucks"]] for k, t in d.items()
                 if t["episodes"]} for d in wander["damage_per_seed"]]
    assert per_seed == [{"straight": [15, 835, took[0], took[0]], "turn": [12, 65, 0, 0]},
                        {"straight": [24, 794, took[1], took[1]], "turn": [21, 106, 0, 0]}]


def test_trial_files_do_not_depend_on_workers(tmp_path: Path) -> None:
    spec = WANDER.spec()
    serial = run(spec, tmp_path / "serial")
    assert run(spec, tmp_path / "pool", workers=2) == serial
    assert trial_bytes(tmp_path / "pool") == trial_bytes(tmp_path / "serial")
    wander = serial["controllers"]["wander"]
    assert wander["start_completion"] == [100.0, 100.0]
    steps = sum(t["steps"] for t in wander["damage_per_seed"][0].values())
    assert steps == 40 * 3  # every robot-step lies in exactly one episode
    found = verify_store(tmp_path / "serial")
    assert found.clean and found.checked == 2, found.problems


def test_trial_files_on_dask_are_the_pools(tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    spec = WANDER.spec()
    serial = run(spec, tmp_path / "serial")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        assert run(spec, tmp_path / "dask", scheduler=cluster.scheduler_address,
                   workers=None) == serial
    assert trial_bytes(tmp_path / "dask") == trial_bytes(tmp_path / "serial")


def test_a_stored_benchmark_resumes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["bench", "--stability", "--controllers", "wander", "--seeds", "2", "--steps", "40",
            "--workers", "1", "--quiet", "--out", str(tmp_path)]
    assert main(argv) == 0
    assert "2 trials run, 0 already stored" in capsys.readouterr().out
    before = (tmp_path / "stability.json").read_bytes()
    (tmp_path / "trials" / "wander_r3_s1.json").unlink()  # as if killed before its end
    assert main(argv) == 0
    assert "1 trials run, 1 already stored" in capsys.readouterr().out
    assert (tmp_path / "stability.json").read_bytes() == before
    assert main(["report", str(tmp_path)]) == 0
    assert "(stability of wander 100.0 %)" in capsys.readouterr().out
    with pytest.raises(OutputError, match=r"placement: stored clear, now random"):
        run_experiment(StabilityPlan(controllers=("wander",), seeds=2, steps=40,
                                     placement="random").spec(), tmp_path, progress=False)


def test_paper_controller_episodes_carry_the_paper_kinds() -> None:
    task = StabilityPlan(controllers=("seeker",), seeds=1, steps=60).spec().tasks()[0]
    result = run_trial(task.config(), task.seed, damage=True)
    assert result.damage is not None
    assert list(result.damage)[: len(KINDS)] == list(KINDS)
    assert set(result.damage) == set(KINDS)  # no unexpected behaviour names
    assert sum(t.steps for t in result.damage.values()) == 60 * 3
    plain = run_trial(task.config(), task.seed)
    assert plain.damage is None and "damage" not in plain.to_dict()
    assert plain.rows == result.rows and plain.layouts == result.layouts  # tallying reads only


def test_tables_and_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["bench", "--stability", "--controllers", "wander", "--seeds", "1", "--steps", "20",
            "--workers", "1", "--quiet", "--set", "controller.escape.k=0.5",
            "--out", str(tmp_path)]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "| wander |" in printed and "took a cluster puck" in printed
    assert "--set {'controller.escape.k': 0.5}" in printed
    data = json.loads((tmp_path / "stability.json").read_text())
    w = data["controllers"]["wander"]
    assert data["plan"]["steps"] == 20 and data["plan"]["sets"] == {"controller.escape.k": 0.5}
    assert data["plan"]["layout"] == "sorted"
    assert set(w["completion"]) == {"mean", "min", "max", "per_seed"}
    assert {"episodes", "took", "share", "pucks", "steps"} <= set(w["damage"]["straight"])
    report = (tmp_path / "report.md").read_text()
    assert "# Stability" in report and "| wander | straight |" in report
    assert build_report(tmp_path)["tables"] in printed  # the same tables from the store alone


@pytest.mark.parametrize(("argv", "message"), [
    (["--seeds", "0"], "--seeds: must be a whole number from 1 to 100000"),
    (["--controllers", "nosuch"], "--controllers: 'nosuch' is not a registered controller"),
    (["--layout", "nosuch"], "--layout: 'nosuch' is not a shipped layout"),
    (["--robot-placement", "near"], "--robot-placement: must be clear or random"),
    (["--set", "robots.nope=1"], "robots.nope: no such config field"),
    (["--set", "controller.name=wander"], "--set controller.name: set by --controllers"),
    (["--robots", "60"], "cannot place 60 robots clear of the layout's pucks"),
    (["--workers", "2", "--scheduler", "tcp://h:1"], "--workers: not used with --scheduler"),
])
def test_bad_flags(tmp_path: Path, argv: list[str], message: str,
                   capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "--stability", "--out", str(tmp_path / "s"), *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and message in err, err
    assert not (tmp_path / "s").exists()  # nothing written


def test_bench_keeps_the_two_benchmarks_apart(capsys: pytest.CaptureFixture[str]) -> None:
    for argv, message in ((["bench", "--seeds", "3"], "--seeds: only with --stability"),
                          (["bench", "--quiet"], "--quiet: only with --stability"),
                          (["bench", "--stability", "--quick"], "--quick: not used with")):
        assert main(argv) == 2
        assert message in capsys.readouterr().err


def test_only_what_set_changed_is_a_departure() -> None:
    """The plan's own knobs are not --set departures: only what --set changed is."""
    plan = StabilityPlan(robots=4, steps=100, sets={"controller.escape.duration": 6})
    assert summarise(plan.spec(), [])["plan"]["sets"] == {"controller.escape.duration": 6}
    assert Config.paper().layout.pucks is None and plan.base().layout.pucks is not None
