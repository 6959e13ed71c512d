"""Shipped layouts and ``--layout``: the sorted table is sorted, sane, and reachable from the
command line; bad names and files give one line and exit status 2."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from patchsort.cli import main
from patchsort.config import Config, ConfigError
from patchsort.layouts import layout_overrides, load_layout, shipped_layouts
from patchsort.metrics import sorting_metrics
from patchsort.world.arena import wall_distance

RUN = ["run", "--controller", "wander", "--steps", "0", "--quiet"]


def sorted_config(**extra: object) -> Config:
    return Config.paper().with_overrides({**layout_overrides("sorted"), **extra})


def test_sorted_layout_ships_three_clusters_of_ten() -> None:
    assert "sorted" in shipped_layouts()
    layout = load_layout("sorted")
    assert layout.robots is None  # robots are placed by the seed
    assert layout.pucks is not None and len(layout.pucks) == 30
    colours = [c for _, _, c in layout.pucks]
    assert {c: colours.count(c) for c in set(colours)} == {"red": 10, "green": 10, "pink": 10}


@pytest.mark.parametrize("rule", ["grid", "distance"])
def test_sorted_layout_is_complete(rule: str) -> None:
    config = sorted_config(**{"metrics.rule": rule})
    xy = np.array([[x, y] for x, y, _ in config.layout.pucks or []])
    col = np.array([config.pucks.colours.index(c) for _, _, c in config.layout.pucks or []])
    m = sorting_metrics(xy, col, config)
    assert m.completion == 100.0 and m.clusters == (1, 1, 1)


def test_sorted_layout_has_no_overlaps_and_room_to_the_rim() -> None:
    config = sorted_config()
    xy = np.array([[x, y] for x, y, _ in config.layout.pucks or []])
    d = np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1)) + 1e3 * np.eye(len(xy))
    assert config.pucks.diameter + 0.02 < d.min() < config.pucks.diameter + 0.1  # touching
    assert wall_distance(config.table, xy[:, 0], xy[:, 1]).min() > 20.0
    col = np.array([c for _, _, c in config.layout.pucks or []])
    centres = [xy[col == c].mean(axis=0) for c in ("red", "green", "pink")]
    gaps = [np.hypot(*(a - b)) for i, a in enumerate(centres) for b in centres[i + 1:]]
    assert min(gaps) > 50.0


def test_run_with_layout_starts_complete(tmp_path: Path) -> None:
    assert main([*RUN, "--layout", "sorted", "--out", str(tmp_path / "r")]) == 0
    rows = list(csv.DictReader((tmp_path / "r" / "metrics.csv").open()))
    assert float(rows[0]["completion"]) == 100.0
    assert "[layout]" in (tmp_path / "r" / "config.toml").read_text()  # repeatable


def test_layout_file_and_set_after_it(tmp_path: Path) -> None:
    f = tmp_path / "two.toml"
    f.write_text('[robots]\ncount = 9\n\n[layout]\npucks = [[10.0, 0.0, "green"], '
                 '[16.4, 0.0, "green"]]\nrobots = [[-20.0, 0.0, 90.0]]\n')
    out = tmp_path / "r"
    assert main([*RUN, "--robots", "1", "--layout", str(f), "--set",
                 'layout.pucks=[[10.0, 5.0, "red"]]', "--out", str(out)]) == 0
    state = json.loads((out / "final_state.json").read_text())
    assert [(p["x"], p["y"], p["colour"]) for p in state["pucks"]] == [(10.0, 5.0, "red")]
    assert state["robots"][0]["x"] == pytest.approx(-20.0)


def _bad_files(tmp: Path) -> dict[str, tuple[str, str]]:
    """name -> (file text, expected message part)."""
    return {
        "nolayout.toml": ("[robots]\ncount = 1\n", "has no [layout] section"),
        "broken.toml": ("[layout\n", "not valid TOML"),
        "empty.toml": ("[layout]\n", "gives neither pucks nor robots"),
        "field.toml": ("[layout]\npucks = [[1.0, 2.0]]\n", "layout.pucks.0"),
        "extra.toml": ('[layout]\npucks = [[1.0, 2.0, "red"]]\nfoo = 1\n', "layout.foo"),
        "colour.toml": ('[layout]\npucks = [[1.0, 2.0, "blue"]]\n', "colour 'blue'"),
    }


@pytest.mark.parametrize("command", ["run", "snapshot", "view"])
def test_bad_layouts_give_one_line_and_status_2(command: str, tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    if command == "view":
        pytest.importorskip("pygame")
    cases = [("nosuch", "'nosuch' is not a shipped layout (choose from sorted)"),
             (str(tmp_path / "missing.toml"), "no such file")]
    for name, (text, part) in _bad_files(tmp_path).items():
        (tmp_path / name).write_text(text)
        cases.append((str(tmp_path / name), part))
    for spec, part in cases:
        argv = [command, "--controller", "wander", "--layout", spec]
        if command != "view":
            argv += ["--out", str(tmp_path / "out")]
        assert main(argv) == 2, spec
        err = capsys.readouterr().err
        assert err.startswith("error: ") and err.count("\n") == 1, err
        assert part in err, err
    assert not (tmp_path / "out").exists()


def test_load_layout_raises_config_error() -> None:
    with pytest.raises(ConfigError, match="--layout: 'x' is not a shipped layout"):
        load_layout("x")
