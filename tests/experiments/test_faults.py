"""Faults as tests, with real processes on loopback: a Dask worker killed mid-trial, Ctrl-C
during ``reproduce``, two runs on one folder, a pool worker killed mid-trial. Each ends with
every trial stored once, the same deterministic content as a serial run, and files whole."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
from exp_helpers import tiny_spec, trial_bytes

from patchsort.experiments import sweep
from patchsort.experiments.integrity import verify_store
from patchsort.experiments.runner import run_experiment
from patchsort.outputs import RunError

#: ``SPEC`` on the command line: 2 trials of 1500 steps, 1 and 2 robots (a second each)
STEPS = 1500
SPEC = tiny_spec(steps=STEPS, trials=2, robots=(1, 2))
TRIALS = len(SPEC.tasks())
ARGS = ["reproduce", "--controllers", "wander", "--robots", "1,2", "--trials", "2",
        "--steps", str(STEPS), "--quiet"]


def _sigint_as_in_a_terminal() -> None:
    """In the child before exec: SIGINT back to its default, as for a command typed in a
    terminal. A suite started as a background job of a script inherits SIGINT ignored
    (POSIX), Python then keeps it ignored, and Ctrl-C could not be tested."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def cli(*args: str) -> subprocess.Popen[str]:
    """``patchsort ARGS`` in its own process group (so a signal reaches its workers too, as
    Ctrl-C in a terminal does), with SIGINT at its default."""
    return subprocess.Popen([sys.executable, "-m", "patchsort.cli", *args], text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True, preexec_fn=_sigint_as_in_a_terminal)


def wait_for(predicate: Any, proc: subprocess.Popen[str] | None = None,
             timeout: float = 90) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        if proc is not None and proc.poll() is not None:
            pytest.fail(f"the run ended first: {proc.communicate()}")
        if time.monotonic() > deadline:
            pytest.fail("timed out")
        time.sleep(0.02)


def serial_reference(tmp_path: Path) -> dict[str, bytes]:
    """The trial files of ``SPEC`` run serially (deterministic part)."""
    ref = tmp_path / "serial"
    run_experiment(SPEC, ref, workers=1, progress=False)
    return trial_bytes(ref)


def kill_once(monkeypatch: pytest.MonkeyPatch, kill: Any) -> list[str]:
    """Call ``kill(key)`` at the first progress report of a running trial (so the trial is
    under way in a worker); returns the keys it was called with."""
    killed: list[str] = []
    partial = sweep.Progress.partial

    def spy(self: sweep.Progress, key: str, frac: float) -> None:
        if not killed and frac < 1:
            killed.append(key)
            kill(key)
        partial(self, key, frac)
    monkeypatch.setattr(sweep.Progress, "partial", spy)
    return killed


@pytest.mark.slow
def test_dask_worker_killed_mid_trial_gives_identical_files(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """SIGKILL to the worker process running a trial: the nanny restarts it, the scheduler
    reruns the trial, and the store matches a serial run byte for byte (provenance aside).
    Two workers, so the rerun need not wait for the restart (a worker that starts too
    slowly on a loaded machine is given up by its nanny). Slow: three worker processes
    start, about 15 s of CPU."""
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        pids: list[int] = []

        def kill(key: str) -> None:
            for ws in list(cluster.scheduler.workers.values()):
                if any(ts.key.startswith(f"patchsort-{key}-") for ts in ws.processing):
                    pids.append(ws.pid)
                    os.kill(ws.pid, signal.SIGKILL)
                    return
        killed = kill_once(monkeypatch, kill)
        out = tmp_path / "dask"
        counts = run_experiment(SPEC, out, scheduler=cluster.scheduler_address,
                                progress=False)
    assert killed and pids, "no worker was killed mid-trial"
    assert counts == {"total": TRIALS, "stored": 0, "ran": TRIALS}
    assert trial_bytes(out) == serial_reference(tmp_path)
    assert verify_store(out).clean


def test_sigint_during_reproduce_leaves_whole_files_and_a_rerun_finishes(
        tmp_path: Path) -> None:
    out = tmp_path / "run"
    proc = cli(*ARGS, "--workers", "2", "--out", str(out))
    wait_for(lambda: any(out.glob("trials/*.json")), proc)
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C: the run and its pool workers
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130 and stderr.strip().splitlines()[-1] == "interrupted", stderr
    files = sorted((out / "trials").iterdir())
    assert files and all(p.suffix == ".json" and not p.name.startswith(".") for p in files)
    assert len(files) < TRIALS and not (out / "report.md").exists()
    found = verify_store(out)
    assert found.clean and found.checked == len(files)  # every file left is whole and checks
    kept = trial_bytes(out)

    counts = run_experiment(SPEC, out, workers=1, progress=False)
    assert counts == {"total": TRIALS, "stored": len(files), "ran": TRIALS - len(files)}
    assert trial_bytes(out) == serial_reference(tmp_path)
    assert all(trial_bytes(out)[name] == data for name, data in kept.items())
    found = verify_store(out)
    assert found.clean and found.checked == TRIALS


def test_a_second_run_on_the_same_folder_is_refused_with_one_line(tmp_path: Path) -> None:
    out = tmp_path / "run"
    long_run = [*ARGS[:-3], "--steps", "40000", "--quiet"]  # holds the lock for a while
    first = cli(*long_run, "--workers", "1", "--out", str(out))
    wait_for(lambda: (out / "run.log").is_file(), first)  # written under the lock
    second = cli(*long_run, "--workers", "1", "--out", str(out))
    stdout, stderr = second.communicate(timeout=60)
    assert first.poll() is None, "the first run ended before the second was refused"
    assert second.returncode == 2 and stdout == ""
    assert stderr == f"error: --out: {out} is in use by another patchsort run\n"
    os.killpg(first.pid, signal.SIGINT)
    first.communicate(timeout=60)
    assert first.returncode == 130
    assert verify_store(out).clean  # the refused run wrote nothing, the first only whole files


def test_a_killed_pool_worker_is_reported_and_its_trial_rerun(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    import multiprocessing as mp

    def kill(key: str) -> None:
        children = mp.active_children()  # the pool's worker processes (spawned by this one)
        assert children
        os.kill(children[0].pid or 0, signal.SIGKILL)
    killed = kill_once(monkeypatch, kill)
    out = tmp_path / "pool"
    counts = run_experiment(SPEC, out, workers=2, progress=False)
    assert killed
    assert counts == {"total": TRIALS, "stored": 0, "ran": TRIALS}
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("warning: a pool worker process died; "
                                                   "rerunning the ")
    assert "restart 1 of at most" in (out / "run.log").read_text()
    assert trial_bytes(out) == serial_reference(tmp_path)
    assert verify_store(out).clean


@pytest.mark.slow
def test_pool_restarts_are_bounded(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                   capsys: pytest.CaptureFixture[str]) -> None:
    """Workers that die every time stop the run with one error after the last restart.
    Slow: two pools of two spawned workers each, about 15 s of CPU."""
    import multiprocessing as mp

    monkeypatch.setattr(sweep, "POOL_RESTARTS", 1)
    partial = sweep.Progress.partial

    def kill_every_time(self: sweep.Progress, key: str, frac: float) -> None:
        for child in mp.active_children():
            os.kill(child.pid or 0, signal.SIGKILL)
        partial(self, key, frac)
    monkeypatch.setattr(sweep.Progress, "partial", kill_every_time)
    with pytest.raises(RunError, match=r"^pool worker processes died 2 times; 2 trials not "
                       r"run \(finished trials are saved; rerun to resume\)$"):
        run_experiment(tiny_spec(steps=STEPS, trials=1, robots=(1, 2)), tmp_path / "p",
                       workers=2, progress=False)
    assert capsys.readouterr().err.count("warning: a pool worker process died") == 1


def _children(pid: int) -> list[int]:
    """Pids of the live processes whose parent is ``pid`` (from /proc)."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


def _gone(pids: list[int]) -> bool:
    return not any(Path(f"/proc/{p}").exists() and
                   Path(f"/proc/{p}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
                   for p in pids)


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
def test_sigterm_to_the_run_alone_stops_its_pool_workers_too(tmp_path: Path) -> None:
    """``kill PID`` (or a scheduler's time limit) reaches the run's process only, not its
    workers: the run stops as on Ctrl-C (exit 143, one line, whole files) and takes its
    pool workers with it, mid-trial, instead of leaving them to finish or wait forever."""
    out = tmp_path / "run"
    long_run = [*ARGS[:-3], "--steps", "40000", "--quiet"]
    proc = cli(*long_run, "--workers", "2", "--out", str(out))
    wait_for(lambda: len(_children(proc.pid)) >= 3, proc)  # two workers and the tracker
    workers = _children(proc.pid)
    time.sleep(1.0)  # the trials under way
    os.kill(proc.pid, signal.SIGTERM)
    _, stderr = proc.communicate(timeout=30)
    assert proc.returncode == 143 and stderr.strip().splitlines()[-1] == "terminated", stderr
    wait_for(lambda: _gone(workers), timeout=10)
    assert verify_store(out).clean


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
@pytest.mark.parametrize("delay", [0.0, 1.0])  # while the workers import; mid-trial
def test_pool_workers_of_a_killed_run_exit_instead_of_waiting_forever(
        tmp_path: Path, delay: float) -> None:
    """SIGKILL gives the run no chance to stop its workers; each notices its parent is gone
    and exits (they would wait on their task queue for ever, a core's memory each), also a
    worker still importing when the run died."""
    out = tmp_path / "run"
    long_run = [*ARGS[:-3], "--steps", "40000", "--quiet"]
    proc = cli(*long_run, "--workers", "2", "--out", str(out))
    wait_for(lambda: len(_children(proc.pid)) >= 3, proc)
    workers = _children(proc.pid)
    time.sleep(delay)
    os.kill(proc.pid, signal.SIGKILL)
    proc.communicate(timeout=30)
    wait_for(lambda: _gone(workers), timeout=10)
    assert verify_store(out).clean
