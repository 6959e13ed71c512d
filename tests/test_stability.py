"""The stability benchmark end to end on short trials: robots placed clear of the sorted
clusters, results independent of the worker count, tables and JSON written, and bad flags
(script and ``patchsort bench --stability``) one line with exit status 2."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from patchsort.cli import main
from patchsort.experiments.damage import KINDS
from patchsort.experiments.stability import (
    StabilityPlan,
    clear_robot_poses,
    format_tables,
    near_pucks,
    run_plan,
    run_seed,
    summarise,
    trial_config,
)
from patchsort.experiments.stability import main as stability_main
from patchsort.world.arena import wall_distance
from patchsort.world.bodies import RobotGeometry

WANDER = StabilityPlan(controllers=("wander",), seeds=2, steps=40)


def test_clear_placement_keeps_robots_off_the_pucks_and_inside() -> None:
    config = StabilityPlan(robots=5).config("wander")
    for seed in range(5):
        poses = clear_robot_poses(config, seed)
        assert poses == clear_robot_poses(config, seed)  # seeded
        xy = np.array([p[:2] for p in poses])
        assert near_pucks(config, xy, clearance=1.9) == 0
        extent = RobotGeometry.from_config(config).extent
        assert (wall_distance(config.table, xy[:, 0], xy[:, 1]) >= extent).all()
    placed = trial_config(config, 3, "clear")
    assert placed.layout.robots is not None and len(placed.layout.robots) == 5
    assert trial_config(config, 3, "random").layout.robots is None


def test_results_do_not_depend_on_workers() -> None:
    serial = run_plan(WANDER, workers=1)
    assert run_plan(WANDER, workers=2) == serial
    assert [r.seed for r in serial] == [0, 1]
    assert all(r.start_completion == 100.0 for r in serial)
    steps = sum(t.steps for t in serial[0].damage.values())
    assert steps == 40 * 3  # every robot-step lies in exactly one episode


def test_paper_controller_episodes_carry_the_paper_kinds() -> None:
    plan = StabilityPlan(controllers=("seeker",), seeds=1, steps=60)
    result = run_seed(plan.config("seeker"), "seeker", 0, "clear")
    assert list(result.damage)[: len(KINDS)] == list(KINDS)
    assert set(result.damage) == set(KINDS)  # no unexpected behaviour names
    assert sum(t.steps for t in result.damage.values()) == 60 * 3


def test_tables_and_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "s.json"
    argv = ["--controllers", "wander", "--seeds", "1", "--steps", "20", "--workers", "1",
            "--set", "controller.escape.k=0.5", "--out", str(out)]
    assert stability_main(argv) == 0
    printed = capsys.readouterr().out
    assert "| wander |" in printed and "took a cluster puck" in printed
    data = json.loads(out.read_text())
    w = data["controllers"]["wander"]
    assert data["plan"]["steps"] == 20 and data["plan"]["sets"] == {"controller.escape.k": 0.5}
    assert set(w["completion"]) == {"mean", "min", "max", "per_seed"}
    assert {"episodes", "took", "share", "pucks", "steps"} <= set(w["damage"]["straight"])
    assert format_tables(summarise(WANDER, run_plan(WANDER)))  # also from the API


@pytest.mark.parametrize(("argv", "message"), [
    (["--seeds", "0"], "--seeds: must be a whole number >= 1"),
    (["--controllers", "nosuch"], "--controllers: 'nosuch' is not a registered controller"),
    (["--layout", "nosuch"], "--layout: 'nosuch' is not a shipped layout"),
    (["--robot-placement", "near"], "--robot-placement: must be clear or random"),
    (["--set", "robots.nope=1"], "robots.nope: no such config field"),
])
def test_bad_flags(argv: list[str], message: str, capsys: pytest.CaptureFixture[str]) -> None:
    for run, args in ((stability_main, argv), (main, ["bench", "--stability", *argv])):
        assert run(args) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: ") and err.count("\n") == 1 and message in err, err


def test_bench_keeps_the_two_benchmarks_apart(capsys: pytest.CaptureFixture[str]) -> None:
    for argv, message in ((["bench", "--seeds", "3"], "--seeds: only with --stability"),
                          (["bench", "--stability", "--quick"], "--quick: not used with")):
        assert main(argv) == 2
        assert message in capsys.readouterr().err
