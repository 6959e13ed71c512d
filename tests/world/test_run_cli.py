"""``patchsort run``: outputs, determinism across processes, repeat from config.toml, bad input."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from patchsort.cli import main

RUN = ["run", "--controller", "wander", "--robots", "3", "--steps", "300", "--quiet"]


def _run_process(out: Path, *extra: str) -> subprocess.CompletedProcess[str]:
    cmd = [sys.executable, "-m", "patchsort.cli", *RUN, "--out", str(out), *extra]
    return subprocess.run(cmd, capture_output=True, text=True, check=False)


def test_outputs_have_the_documented_form(tmp_path: Path) -> None:
    assert main([*RUN, "--seed", "7", "--out", str(tmp_path / "r")]) == 0
    out = tmp_path / "r"
    header, *rows = (out / "metrics.csv").read_text().splitlines()
    assert header.startswith("step,completion,n_clusters,largest_red,largest_green,largest_pink")
    assert [int(r.split(",")[0]) for r in rows] == [0, 100, 200, 300]
    state = json.loads((out / "final_state.json").read_text())
    assert state["step"] == 300 and len(state["pucks"]) == 30 and len(state["robots"]) == 3
    assert set(state["pucks"][0]) == {"x", "y", "colour"}
    assert set(state["robots"][0]) == {"x", "y", "heading", "carrying", "behaviour"}
    assert "seed = 7" in (out / "config.toml").read_text()


def test_two_processes_give_identical_bytes_and_another_seed_differs(tmp_path: Path) -> None:
    for name, seed in (("a", "5"), ("b", "5"), ("c", "6")):
        res = _run_process(tmp_path / name, "--seed", seed)
        assert res.returncode == 0, res.stderr
    for f in ("metrics.csv", "final_state.json", "config.toml"):
        assert (tmp_path / "a" / f).read_bytes() == (tmp_path / "b" / f).read_bytes()
    a = json.loads((tmp_path / "a" / "final_state.json").read_text())
    c = json.loads((tmp_path / "c" / "final_state.json").read_text())
    assert a["pucks"] != c["pucks"]


def test_config_toml_repeats_the_trial(tmp_path: Path) -> None:
    assert main([*RUN, "--seed", "3", "--out", str(tmp_path / "a")]) == 0
    again = ["run", "--config", str(tmp_path / "a" / "config.toml"), "--quiet",
             "--out", str(tmp_path / "b")]
    assert main(again) == 0
    for f in ("metrics.csv", "final_state.json"):
        assert (tmp_path / "a" / f).read_bytes() == (tmp_path / "b" / f).read_bytes()


def test_non_empty_folder_is_refused_and_kept(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                              ) -> None:
    out = tmp_path / "r"
    out.mkdir()
    (out / "precious.txt").write_text("keep me")
    assert main([*RUN, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--out" in err and "not empty" in err and err.count("\n") == 1
    assert (out / "precious.txt").read_text() == "keep me"
    assert main([*RUN, "--out", str(out), "--force"]) == 0


@pytest.mark.parametrize("argv, needle", [
    (["run", "--robots", "-2", "--out", "x"], "robots.count"),
    (["run", "--controller", "nosuch", "--out", "x"], "controller.name"),
    (["run", "--config", "/nonexistent.toml", "--out", "x"], "--config"),
    (["run", "--set", "camera.width", "--out", "x"], "--set"),
    (["run", "--steps", "ten", "--out", "x"], "--steps"),
    (["run"], "--out"),
])
def test_bad_input_is_one_line_exit_2(argv: list[str], needle: str, tmp_path: Path,
                                      capsys: pytest.CaptureFixture[str],
                                      monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1 and "Traceback" not in err
    assert not (tmp_path / "x").exists()


def test_bad_config_file_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("[pucks]\ndiameter = -1\n")
    assert main(["run", "--config", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "pucks.diameter" in err and err.count("\n") == 1


def test_outputs_get_the_usual_permissions(tmp_path: Path) -> None:
    assert main([*RUN, "--out", str(tmp_path / "r")]) == 0
    mode = (tmp_path / "r" / "metrics.csv").stat().st_mode & 0o777
    assert mode & 0o044 == 0o044  # readable by group and others under the usual umask
