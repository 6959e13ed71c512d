"""Rendering and measuring in parallel threads give the same results as on one thread."""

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
