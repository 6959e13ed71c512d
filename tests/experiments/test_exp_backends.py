"""The same seeds give byte-identical trial files serially, on a 2-process pool and on a
real Dask LocalCluster (scheduler and workers on loopback, started here)."""

from __future__ import annotations

import re
import time
from pathlib import Path

import pytest
from exp_helpers import tiny_spec, trial_bytes

from patchsort.experiments import sweep
from patchsort.experiments.runner import run_experiment
from patchsort.experiments.sweep import SchedulerError, connect


def test_serial_pool_and_dask_give_identical_trial_files(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    distributed = pytest.importorskip("distributed")
    seen: list[tuple[str, float]] = []
    partial = sweep.Progress.partial
    monkeypatch.setattr(sweep.Progress, "partial",
                        lambda self, k, f: (seen.append((k, f)), partial(self, k, f)))
    spec = tiny_spec(steps=1000, trials=2, robots=(2, 3))
    progress = {}
    run_experiment(spec, tmp_path / "serial", workers=1, progress=False)
    progress["serial"], seen[:] = set(seen), []
    run_experiment(spec, tmp_path / "pool", workers=2, progress=False)
    progress["pool"], seen[:] = set(seen), []
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        counts = run_experiment(spec, tmp_path / "dask", scheduler=cluster.scheduler_address,
                                progress=False)
    progress["dask"] = set(seen)
    assert counts == {"total": 4, "stored": 0, "ran": 4}
    # per-trial progress reaches the bar from every backend (every 500 steps of each trial;
    # Dask events travel apart from results, so only some need to have arrived)
    assert ("wander_r3_s1", 0.5) in progress["serial"] and len(progress["serial"]) == 8
    assert progress["pool"] == progress["serial"]
    assert progress["dask"] and progress["dask"] <= progress["serial"]
    serial = trial_bytes(tmp_path / "serial")
    assert len(serial) == 4
    assert trial_bytes(tmp_path / "pool") == serial
    assert trial_bytes(tmp_path / "dask") == serial
    # the manifests agree too; times and hosts live only in run.log
    manifest = (tmp_path / "serial" / "experiment.json").read_bytes()
    assert (tmp_path / "pool" / "experiment.json").read_bytes() == manifest
    assert (tmp_path / "dask" / "experiment.json").read_bytes() == manifest
    assert "dask tcp://127.0.0.1" in (tmp_path / "dask" / "run.log").read_text()


def test_pool_workers_live_for_the_whole_run(tmp_path: Path) -> None:
    """Kernels compile once per worker process: 6 trials on 2 workers use 2 processes."""
    spec = tiny_spec(steps=300, trials=3, robots=(2, 3))
    run_experiment(spec, tmp_path / "pool", workers=2, progress=False)
    log = (tmp_path / "pool" / "run.log").read_text()
    hosts = set(re.findall(r"^trial \S+ .+ on (\S+)$", log, re.M))
    assert len(re.findall(r"^trial ", log, re.M)) == 6
    assert len(hosts) <= 2


def test_unreachable_scheduler_fails_fast_with_one_line() -> None:
    t0 = time.monotonic()
    with pytest.raises(SchedulerError) as info:
        connect("tcp://127.0.0.1:9", timeout=5)
    assert time.monotonic() - t0 < 10
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith("--scheduler: cannot reach")


@pytest.mark.parametrize("address", ["nonsense", "tcp://", "http://127.0.0.1:9", "tcp://h:x"])
def test_malformed_scheduler_address_is_refused_at_once(address: str) -> None:
    t0 = time.monotonic()
    with pytest.raises(SchedulerError, match="is not a scheduler address"):
        connect(address)
    assert time.monotonic() - t0 < 1


def test_longest_trials_are_sent_first() -> None:
    """Bigger swarms go first so that the pool does not finish on one long trial."""
    tasks = tiny_spec(robots=(2, 5, 3)).tasks()
    order = [t.config().robots.count for t in sweep.longest_first(tasks)]
    assert order == sorted(order, reverse=True)
    assert sorted(t.key for t in sweep.longest_first(tasks)) == sorted(t.key for t in tasks)


def test_a_run_starts_with_its_biggest_swarms(tmp_path: Path) -> None:
    run_experiment(tiny_spec(steps=50, trials=1, robots=(2, 5)), tmp_path, workers=1,
                   progress=False)
    ran = re.findall(r"^trial (\S+) ", (tmp_path / "run.log").read_text(), flags=re.M)
    assert [k.split("_")[1] for k in ran] == ["r5", "r2"]
