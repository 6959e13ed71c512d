"""run_trial is pure and picklable; the grid turns flags into the right task list."""

from __future__ import annotations

import pickle

import pytest
from exp_helpers import tiny_spec

from patchsort.config import Config, ConfigError
from patchsort.experiments.grid import ExperimentSpec, check_axes, parse_grid
from patchsort.experiments.store import trial_text
from patchsort.experiments.trial import TrialResult, run_trial, stops


def wander(steps: int = 700, robots: int = 2) -> Config:
    return Config.paper().with_overrides({"controller.name": "wander", "robots.count": robots,
                                          "experiment.steps": steps})


def test_run_trial_is_repeatable_and_picklable() -> None:
    seen: list[tuple[int, int]] = []
    a = run_trial(wander(), 3, lambda d, t: seen.append((d, t)))
    b = run_trial(wander(), 3)
    assert a == b
    assert pickle.loads(pickle.dumps(a)) == a
    assert TrialResult.from_dict(a.to_dict()) == a
    assert seen[-1] == (700, 700) and seen == sorted(seen)
    assert run_trial(wander(), 4) != a


def test_trial_layouts_series_and_config() -> None:
    r = run_trial(wander(700), 5)
    assert [lay.step for lay in r.layouts] == [0, 350, 700]
    assert [row[0] for row in r.rows] == [float(s) for s in range(0, 701, 100)]
    assert r.columns[:2] == ("step", "completion")
    # the layout metrics at a logged step are the logged row
    assert r.layouts[-1].metrics == r.rows[-1][1:]
    assert len(r.layouts[0].puck_xy) == 30
    cfg = Config.from_toml(r.config_toml)
    assert cfg.experiment.seed == 5 and cfg.experiment.steps == 700
    assert run_trial(cfg, 5) == r  # the stored config repeats the trial


def test_stops_cover_half_time_and_end() -> None:
    assert stops(1200, 500) == [500, 600, 1000, 1200]
    assert stops(1) == [1]
    assert stops(0) == []
    assert [lay.step for lay in run_trial(wander(1), 0).layouts] == [0, 0, 1]


def test_grid_aliases_seeds_and_keys() -> None:
    axes = parse_grid(["robots=2,3", "controller.colour_back_up.tau_match=0.2,0.25"])
    assert [a.field for a in axes] == ["robots.count", "controller.colour_back_up.tau_match"]
    spec = ExperimentSpec(wander().to_toml(), tuple(axes), trials=3, seed_base=10)
    tasks = spec.tasks()
    assert len(tasks) == 2 * 2 * 3
    assert len({t.key for t in tasks}) == len(tasks)
    assert tasks[0].key == "wander_r2_controller.colour_back_up.tau_match=0.2_s10"
    assert [t.seed for t in tasks[:3]] == [10, 11, 12]
    cfg = tasks[-1].config()
    assert cfg.robots.count == 3 and cfg.controller.colour_back_up.tau_match == 0.25
    assert spec.group_names == ["controller", "robots", "controller.colour_back_up.tau_match"]


@pytest.mark.parametrize("items, words", [
    (["robots"], "FIELD=V1,V2"),
    (["robots="], "one or more values"),
    (["robots=2", "robots=3"], "given twice"),
    (["robots=2,2"], "repeated"),
])
def test_bad_grid_items(items: list[str], words: str) -> None:
    with pytest.raises(ConfigError, match=words):
        parse_grid(items)


@pytest.mark.parametrize("item, words", [
    ("robots=-1", "--grid robots=-1: robots.count"),
    ("nosuch.field=1", "no such config section"),
    ("controller=nosuch", "not a registered controller"),
])
def test_grid_values_checked_against_config(item: str, words: str) -> None:
    with pytest.raises(ConfigError, match=words):
        check_axes(wander(), parse_grid([item]))


def test_trial_file_text_is_deterministic() -> None:
    spec = tiny_spec(steps=200, trials=1, robots=(2,))
    task = spec.tasks()[0]
    r = run_trial(task.config(), task.seed)
    assert r.config_toml == task.config_toml
    assert trial_text(task, r) == trial_text(task, run_trial(task.config(), task.seed))
