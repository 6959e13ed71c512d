"""A run killed with SIGKILL mid-way and rerun ends with every trial exactly once and the
same results as an uninterrupted run; a folder of another experiment is refused."""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pytest
from exp_helpers import tiny_spec, trial_bytes

from patchsort.experiments.runner import run_experiment
from patchsort.outputs import OutputError
from patchsort.reports.build import build_report

ARGS = ["reproduce", "--controllers", "wander", "--robots", "2,3", "--trials", "6",
        "--steps", "2000", "--quiet"]


def cli(*args: str, **kw: object) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, "-m", "patchsort.cli", *args], text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True, **kw)  # type: ignore[call-overload]


def test_sigkill_then_resume_gives_every_trial_once(tmp_path: Path) -> None:
    out = tmp_path / "killed"
    proc = cli(*ARGS, "--workers", "2", "--out", str(out))
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if len(list(out.glob("trials/*.json"))) >= 2:
            break
        if proc.poll() is not None:
            pytest.fail(f"run ended before it could be killed: {proc.communicate()}")
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)  # the run and its pool workers, mid-way
    proc.wait()
    partial = trial_bytes(out)
    assert 2 <= len([n for n in partial if n.endswith(".json")]) < 12
    assert not (out / "report.md").exists()

    again = cli(*ARGS, "--workers", "2", "--out", str(out))
    stdout, stderr = again.communicate(timeout=120)
    assert again.returncode == 0, stderr
    assert "already stored" in stdout

    reference = tmp_path / "reference"
    run_experiment(tiny_spec(steps=2000, trials=6, robots=(2, 3)), reference, workers=1,
                   progress=False)
    build_report(reference)
    final = trial_bytes(out)
    assert sorted(final) == sorted(trial_bytes(reference)) and len(final) == 12
    assert final == trial_bytes(reference)
    for name, data in partial.items():  # trials stored before the kill were kept as they were
        assert final[name] == data
    for name in ("trials.csv", "summary.csv", "report.md"):
        assert (out / name).read_bytes() == (reference / name).read_bytes()
    rows = list(csv.DictReader((out / "trials.csv").open()))
    per_trial = Counter((r["controller"], r["robots"], r["seed"]) for r in rows)
    assert len(per_trial) == 12 and set(per_trial.values()) == {21}


def test_rerun_of_a_finished_experiment_runs_nothing(tmp_path: Path) -> None:
    spec = tiny_spec(steps=200)
    assert run_experiment(spec, tmp_path / "r", workers=1, progress=False)["ran"] == 4
    before = trial_bytes(tmp_path / "r")
    counts = run_experiment(spec, tmp_path / "r", workers=1, progress=False)
    assert counts == {"total": 4, "stored": 4, "ran": 0}
    assert trial_bytes(tmp_path / "r") == before


def test_a_different_experiment_is_refused(tmp_path: Path) -> None:
    run_experiment(tiny_spec(steps=200), tmp_path / "r", workers=1, progress=False)
    before = {p: p.read_bytes() for p in (tmp_path / "r").rglob("*") if p.is_file()}
    with pytest.raises(OutputError, match=r"different experiment \(experiment.steps: stored "
                       r"200, now 300\)"):
        run_experiment(tiny_spec(steps=300), tmp_path / "r", workers=1, progress=False)
    with pytest.raises(OutputError, match=r"different experiment \(trials: stored 2, now 3\)"):
        run_experiment(tiny_spec(steps=200, trials=3), tmp_path / "r", workers=1,
                       progress=False)
    after = {p: p.read_bytes() for p in (tmp_path / "r").rglob("*") if p.is_file()}
    assert after == before


def test_a_foreign_trial_file_is_never_overwritten(tmp_path: Path) -> None:
    spec = tiny_spec(steps=200)
    run_experiment(spec, tmp_path / "r", workers=1, progress=False)
    first, second = sorted((tmp_path / "r" / "trials").iterdir())[:2]
    second.write_bytes(first.read_bytes())  # a file holding some other trial
    with pytest.raises(OutputError, match="does not match this experiment"):
        run_experiment(spec, tmp_path / "r", workers=1, progress=False)
    assert second.read_bytes() == first.read_bytes()


def test_a_store_written_before_new_config_fields_resumes() -> None:
    """A manifest whose config lacks sections added since (here the local map's
    ``controller.vfh``, whose defaults change no paper run) is the same experiment; a changed
    value is still named."""
    import tomllib

    import tomli_w

    from patchsort.config import Config
    from patchsort.experiments.store import manifest_difference

    now = Config.paper().to_toml()
    data = tomllib.loads(now)
    del data["controller"]["vfh"]
    before = tomli_w.dumps(data)
    assert before != now
    new = {"trials": 4, "seed_base": 0, "grid": [], "base_config": now}
    assert manifest_difference({**new, "base_config": before}, new) is None
    data["pucks"]["per_colour"] = 7
    changed = {**new, "base_config": tomli_w.dumps(data)}
    assert manifest_difference(changed, new) == "pucks.per_colour: stored 7, now 10"
