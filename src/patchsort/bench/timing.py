"""What every part of ``patchsort bench`` times with: CPU-time medians, trial states, the
machine's name.

CPU time (``time.process_time``) rather than wall time for the parts that time one call in
this process: other work on a shared machine inflates it far less. Every figure is a median
of repetitions, and the parts compare it with a reference timed the same way in the same run.
"""

from __future__ import annotations

import os
import platform
import statistics
import time
from collections.abc import Callable

from patchsort.config import Config
from patchsort.simulation import Simulation
from patchsort.world.state import WorldState


def median_cpu_time(fn: Callable[[], object], calls: int, repeats: int) -> float:
    """Seconds of CPU time per call of ``fn``: the median over ``repeats`` repetitions of
    ``calls`` calls, after one call that compiles and fills caches."""
    fn()
    per_call = []
    for _ in range(repeats):
        t0 = time.process_time()
        for _ in range(calls):
            fn()
        per_call.append((time.process_time() - t0) / calls)
    return statistics.median(per_call)


def trial_states(config: Config, n: int, every: int, seed: int = 1) -> list[WorldState]:
    """``n`` states of a trial, ``every`` control steps apart: ordinary moments and crowded
    ones (robots face to face, pucks in scoops), which a single state would not cover."""
    sim = Simulation(config, seed=seed)
    states = []
    for _ in range(n):
        sim.step(every)
        states.append(sim.state())
    return states


def machine() -> str:
    """One line naming the machine the figures were measured on."""
    return (f"{platform.machine()}, {os.cpu_count()} cores, Python "
            f"{platform.python_version()}, {platform.system()} {platform.release()}")
