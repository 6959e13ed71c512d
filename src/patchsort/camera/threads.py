"""How many threads the camera's compiled kernels (render and measure) run on.

DESIGN: one thread by default. The kernels' parallel loops give each robot's frame a thread
of its own, which pays on an idle machine (1.2x for 3 robots on 2 cores) and costs dearly on
a busy one: when another job holds the cores, every parallel region waits for a worker
thread the scheduler has set aside, and a trial fell to 3 % of its quiet speed (71 against
2,250 steps/s), where one thread kept 865 (``patchsort bench`` measures both, quiet and
with a CPU-bound competitor per core). A laptop doing anything else, a shared cluster node
and two sweeps at once are all busy machines, so threads are opt-in: ``PATCHSORT_THREADS``
= a number, or ``all`` (numba's pool, one thread per core). The frames' bytes do not depend
on the thread count (each frame has its own rows of every buffer), so the knob changes
speed, never a result. Experiment workers always run one thread: one trial per core.
"""

from __future__ import annotations

import os

from patchsort.config import ConfigError

#: the environment variable that sets the camera kernels' thread count
THREADS_ENV = "PATCHSORT_THREADS"
DEFAULT_THREADS = 1
#: set in experiment workers: every trial of the process runs on this many threads
_worker_threads: int | None = None


def _pool_size() -> int:
    from numba import config

    return int(config.NUMBA_NUM_THREADS)  # type: ignore[attr-defined]


def wanted_threads(value: str | None = None) -> int:
    """The thread count that ``value`` (default ``$PATCHSORT_THREADS``, or one in an
    experiment worker) asks for.

    Raises:
        ConfigError: the value is neither a whole number from 1 to the pool size nor "all".
    """
    if value is None and _worker_threads is not None:
        return _worker_threads
    text = (os.environ.get(THREADS_ENV, "") if value is None else value).strip().lower()
    pool = _pool_size()
    if text == "":
        return DEFAULT_THREADS
    if text == "all":
        return pool
    if text.isdigit() and 1 <= int(text) <= pool:
        return int(text)
    raise ConfigError(f"{THREADS_ENV}: {text!r} is not allowed (a whole number from 1 to "
                      f"{pool}, or 'all')")


def use_threads(n: int | None = None) -> int:
    """Run the calling thread's camera kernels on ``n`` threads (default ``wanted_threads()``;
    numba's setting is per calling thread); returns the count set."""
    import numba

    count = wanted_threads() if n is None else n
    numba.set_num_threads(count)
    return count


def one_thread_per_trial() -> None:
    """For an experiment worker: this process's trials run their kernels on one thread
    each, whatever ``PATCHSORT_THREADS`` says, so N workers use N cores."""
    global _worker_threads
    _worker_threads = 1
    use_threads(1)
