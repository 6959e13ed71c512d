"""Rendering in parallel threads gives the same bytes as on one thread."""

from __future__ import annotations

import numba
import numpy as np

from patchsort import Config, Simulation


def test_frames_do_not_depend_on_the_thread_count() -> None:
    sim = Simulation(Config.paper().with_overrides({"robots.count": 5}), seed=4)
    sim.step(30)
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = sim.sensor.render(sim.state()).copy()
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        many = sim.sensor.render(sim.state()).copy()
    finally:
        numba.set_num_threads(before)
    assert np.array_equal(one, many)
    assert (one >= 4).any(), "the scene should show pucks"
