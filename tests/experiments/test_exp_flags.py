"""Bad input to reproduce / sweep / report: one clear line, exit status 2, and nothing
already stored is touched."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from exp_helpers import tiny_spec

from patchsort.cli import main
from patchsort.experiments.runner import run_experiment
from patchsort.reports.build import build_report

SAME = ["--controllers", "wander", "--robots", "2,3", "--trials", "2", "--steps", "200"]


@pytest.fixture(scope="module")
def stored(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("stored") / "r"
    run_experiment(tiny_spec(steps=200), out, workers=1, progress=False)
    build_report(out)
    return out


def snapshot(folder: Path) -> dict[str, tuple[bytes, int]]:
    return {str(p): (p.read_bytes(), p.stat().st_mtime_ns)
            for p in sorted(folder.rglob("*")) if p.is_file()}


def one_line_error(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1, err
    return err


BAD = [
    (["--controllers", "nosuch"], "--controllers: 'nosuch' is not a registered controller"),
    (["--controllers", ","], "--controllers: give one or more names"),
    (["--robots", ""], "--robots: give one or more whole numbers"),
    (["--robots", "2,x"], "--robots: 'x' is not a whole number"),
    (["--robots", "0"], "--robots: '0' is not a whole number from 1 to 64"),
    (["--trials", "0"], "--trials: must be a whole number from 1 to 100000 (got '0')"),
    (["--steps", "-5"], "--steps: must be a whole number >= 1"),
    (["--seed-base", "x"], "--seed-base: must be a whole number"),
    (["--workers", "0"], "--workers: must be a whole number from 1 to 1024"),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:9"], "--workers: not used with"),
    (["--trials", "3"], "holds a different experiment (trials: stored 2, now 3)"),
    (["--robots", "2,3,4"], "holds a different experiment (grid robots.count: stored [2, 3], "
     "now [2, 3, 4])"),
]


@pytest.mark.parametrize("extra, words", BAD)
def test_bad_reproduce_flags(stored: Path, capsys: pytest.CaptureFixture[str],
                             extra: list[str], words: str) -> None:
    before = snapshot(stored)
    err = one_line_error(["reproduce", *SAME, *extra, "--out", str(stored)], capsys)
    assert words in err
    assert snapshot(stored) == before


def test_unreachable_scheduler(stored: Path, capsys: pytest.CaptureFixture[str]) -> None:
    before = snapshot(stored)
    t0 = time.monotonic()
    err = one_line_error(["reproduce", *SAME, "--scheduler", "tcp://127.0.0.1:9",
                          "--out", str(stored)], capsys)
    assert time.monotonic() - t0 < 10
    assert "--scheduler: cannot reach a Dask scheduler at 'tcp://127.0.0.1:9'" in err
    assert snapshot(stored) == before


def test_out_is_a_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    f = tmp_path / "file.txt"
    f.write_text("keep me")
    err = one_line_error(["reproduce", *SAME, "--out", str(f)], capsys)
    assert "--out:" in err and "is not a folder" in err
    assert f.read_text() == "keep me"
    err = one_line_error(["sweep", "--grid", "robots=2", "--out", str(f)], capsys)
    assert f.read_text() == "keep me"


def test_out_holding_other_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "notes.txt").write_text("mine")
    err = one_line_error(["reproduce", *SAME, "--out", str(tmp_path)], capsys)
    assert "is not empty and holds no experiment.json" in err
    assert [p.name for p in tmp_path.iterdir()] == ["notes.txt"]


@pytest.mark.parametrize("extra, words", [
    (["--grid", "robots"], "--grid 'robots': must look like FIELD=V1,V2"),
    (["--grid", "robots=2", "--grid", "robots=3"], "given twice"),
    (["--grid", "nosuch=1"], "--grid nosuch=1: nosuch: no such config field"),
    (["--grid", "controller=nosuch"], "'nosuch' is not a registered controller"),
    (["--grid", "controller.colour_back_up.tau_match=2"], "tau_match"),
    (["--set", "robots.count=-1"], "--set robots.count"),
    (["--config", "/nonexistent.toml"], "--config: no such file"),
    (["--trials", "0"], "--trials: must be a whole number from 1"),
])
def test_bad_sweep_flags(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                         extra: list[str], words: str) -> None:
    out = tmp_path / "s"
    err = one_line_error(["sweep", "--set", "controller.name=wander", *extra,
                          "--out", str(out)], capsys)
    assert words in err
    assert not out.exists()


def test_report_of_a_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    f = tmp_path / "x"
    f.write_text("")
    one_line_error(["report", str(f)], capsys)


def test_sweep_runs_a_grid(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "s"
    argv = ["sweep", "--set", "controller.name=wander", "--steps", "200", "--grid", "robots=2,3",
            "--grid", "controller.wander.turn_probability=0.01,0.05", "--trials", "2",
            "--workers", "1", "--quiet", "--out", str(out)]
    assert main(argv) == 0
    assert len(list((out / "trials").glob("*.json"))) == 8
    header = (out / "summary.csv").read_text().splitlines()[0]
    assert header.startswith("controller,robots,controller.wander.turn_probability,trials,")
    assert "the grid varies controller.wander.turn_probability" in (out / "report.md").read_text()
    capsys.readouterr()
    assert main(argv) == 0
    assert "0 trials run, 8 already stored" in capsys.readouterr().out


def test_quick_defaults_to_its_own_folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    """--quick never lands in (and so never blocks) the full run's results/paper."""
    monkeypatch.chdir(tmp_path)
    argv = ["reproduce", "--quick", "--controllers", "wander", "--robots", "2", "--trials", "1",
            "--steps", "100", "--workers", "1", "--quiet"]
    assert main(argv) == 0
    assert (tmp_path / "results" / "quick" / "report.md").is_file()
    assert not (tmp_path / "results" / "paper").exists()
