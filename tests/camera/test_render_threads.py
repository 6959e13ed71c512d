"""Rendering and measuring in parallel threads give the same results as on one thread; a
trial runs on one thread unless ``PATCHSORT_THREADS`` asks for more, experiment workers on
one whatever it says."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numba
import numpy as np
import pytest

from patchsort import Config, Simulation
from patchsort.camera import threads
from patchsort.config import ConfigError


def test_frames_do_not_depend_on_the_thread_count() -> None:
    sim = Simulation(Config.paper().with_overrides({"robots.count": 5}), seed=4)
    sim.step(30)
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = sim.sensor.render(sim.state()).copy()
        seen_one = sim.sensor.perceive()
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        many = sim.sensor.render(sim.state()).copy()
        seen_many = sim.sensor.perceive()
    finally:
        numba.set_num_threads(before)
    assert np.array_equal(one, many)
    assert repr(seen_one) == repr(seen_many)
    assert sum(len(p.blobs) for p in seen_one) > 0
    assert (one >= 4).any(), "the scene should show pucks"


def test_a_trial_runs_its_kernels_on_one_thread_unless_asked(
        monkeypatch: pytest.MonkeyPatch) -> None:
    config = Config.paper().with_overrides({"robots.count": 2})
    before = numba.get_num_threads()
    try:
        monkeypatch.delenv(threads.THREADS_ENV, raising=False)
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        Simulation(config, seed=1).step(1)
        assert numba.get_num_threads() == 1
        monkeypatch.setenv(threads.THREADS_ENV, "all")
        Simulation(config, seed=1).step(1)
        assert numba.get_num_threads() == numba.config.NUMBA_NUM_THREADS
    finally:
        numba.set_num_threads(before)


@pytest.mark.parametrize("text", ["0", "-1", "two", "1.5", str(10**6)])
def test_a_thread_count_out_of_range_is_one_line_naming_the_variable(text: str) -> None:
    with pytest.raises(ConfigError, match=f"^{threads.THREADS_ENV}: .* is not allowed"):
        threads.wanted_threads(text)


def test_a_bad_thread_count_stops_the_command_with_status_2(tmp_path: Path) -> None:
    env = {**os.environ, threads.THREADS_ENV: "many"}
    res = subprocess.run([sys.executable, "-m", "patchsort.cli", "run", "--steps", "2",
                          "--quiet", "--out", str(tmp_path / "r")], env=env,
                         capture_output=True, text=True, check=False)
    assert res.returncode == 2, res.stderr
    assert res.stderr.startswith(f"error: {threads.THREADS_ENV}: ") and res.stderr.count("\n") == 1
    assert not (tmp_path / "r").exists()


def test_experiment_workers_keep_one_thread_whatever_the_variable_says(
        monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(threads.THREADS_ENV, "all")
    monkeypatch.setattr(threads, "_worker_threads", None)
    before = numba.get_num_threads()
    try:
        threads.one_thread_per_trial()
        Simulation(Config.paper().with_overrides({"robots.count": 2}), seed=1).step(1)
        assert numba.get_num_threads() == 1 and threads.wanted_threads() == 1
    finally:
        numba.set_num_threads(before)


def test_a_bad_thread_count_stops_any_command_before_it_writes(tmp_path: Path) -> None:
    """Checked before dispatch: an experiment (whose pool workers force one thread) is
    refused too, before its store exists."""
    env = {**os.environ, threads.THREADS_ENV: "0"}
    out = tmp_path / "sweep"
    res = subprocess.run([sys.executable, "-m", "patchsort.cli", "sweep", "--grid", "robots=1",
                          "--trials", "1", "--steps", "2", "--workers", "2", "--quiet",
                          "--out", str(out)], env=env, capture_output=True, text=True,
                         check=False)
    assert res.returncode == 2, res.stderr
    assert res.stderr.startswith(f"error: {threads.THREADS_ENV}: ")
    assert not out.exists()
