"""Run an experiment's missing trials serially, on a local process pool or on Dask.

The runner sends each ``Task`` (its resolved config as TOML and its seed) to a worker,
which calls the pure ``run_trial``; the result comes back to this process, which writes the
trial file the moment it arrives. Workers never touch the store, so a killed run leaves
only whole trial files, and a rerun runs only the missing ones.

Backends:

* ``workers == 1`` and no scheduler: in this process, one trial after another.
* ``workers > 1``: a ``concurrent.futures.ProcessPoolExecutor`` (spawned processes). Worker
  processes live for the whole run, so compiled kernels (numba, cached on disk with
  ``cache=True``) are compiled or loaded once per worker, not per trial; each worker uses
  one numba thread so that N workers use N cores.
* ``scheduler="tcp://host:8786"``: a running Dask distributed scheduler; the trials run on
  its workers (which need ``patchsort`` installed, the same version). Start one by hand::

      dask scheduler                                  # on the head node
      dask worker tcp://HEAD:8786 --nworkers 8 --nthreads 1   # on each compute node
      patchsort reproduce --out results/paper --scheduler tcp://HEAD:8786

  or, on a SLURM or PBS cluster, with ``dask-jobqueue`` (``pip install dask-jobqueue``)::

      # cluster.py -- keep this running while patchsort uses it
      from dask_jobqueue import SLURMCluster     # or PBSCluster
      cluster = SLURMCluster(cores=8, processes=8, memory="16GB", walltime="04:00:00",
                             job_extra_directives=["--partition=compute"],
                             scheduler_options={"port": 8786})
      cluster.scale(jobs=4)                      # 4 batch jobs x 8 single-thread workers
      print(cluster.scheduler_address)           # pass this to --scheduler
      input("press Enter to shut the cluster down")

  ``processes == cores`` gives single-threaded workers (one trial per core). Each batch
  job must see the same Python environment (``job_script_prologue=["source venv/bin/activate"]``).
  Results come back to the machine that runs ``patchsort``, which alone writes the store.

A worker that dies is not a lost trial. On a pool, the dead process breaks the pool: the
runner says so in one line, builds a new pool and reruns the trials that had not finished
(at most ``POOL_RESTARTS`` times). On Dask, the scheduler reschedules the trials of a dead
worker by itself (a nanny restarts the worker). Either way the rerun gives the same result:
a trial is a pure function of its config and seed.

Per-trial progress reaches the bar through a multiprocessing queue (pool) or Dask worker
events (``log_event``/``subscribe_topic``); the bar counts trials done, with the running
trials' fractions, and an ETA.
"""

from __future__ import annotations

import os
import re
import socket
import sys
import threading
import time
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from typing import Any

from tqdm import tqdm

from patchsort._version import __version__
from patchsort.camera.threads import one_thread_per_trial
from patchsort.config import ConfigError
from patchsort.experiments.grid import Task
from patchsort.experiments.provenance import trial_provenance, version_of
from patchsort.experiments.store import Store
from patchsort.experiments.trial import TrialResult, run_trial
from patchsort.outputs import OutputError, RunError

PROGRESS_TOPIC = "patchsort-progress"
#: what a Dask scheduler address looks like: [scheme://]host:port (IPv6 hosts in brackets)
ADDRESS = re.compile(r"^((tcp|tls|ws|wss|ucx)://)?(\[[0-9a-fA-F:.]+\]|[A-Za-z0-9_.-]+):\d{1,5}$")
_QUEUE: Any = None  # the pool worker's progress queue (set by the initializer)
#: times a broken process pool (a worker process died) is rebuilt before the run stops
POOL_RESTARTS = 3


class SchedulerError(ConfigError):
    """The Dask scheduler cannot be reached or used (a one-line user error)."""


@dataclass(frozen=True)
class TaskOutput:
    """What a worker sends back: the result, wall time and host for ``run.log``, and the
    worker's provenance block for the trial file (versions it ran with, wall time).
    ``cpu_seconds`` is the worker process's CPU time for the trial (``run.log`` only): on
    shared cores it measures the trial's cost where wall time measures the neighbours too."""

    key: str
    result: TrialResult
    seconds: float
    host: str
    provenance: dict[str, Any] = field(default_factory=dict)
    cpu_seconds: float = float("nan")


def execute_task(task: Task, channel: str = "none") -> TaskOutput:
    """Run one task on whatever worker this is; report progress on ``channel``
    (``"none"``, ``"queue"`` for the pool's queue, ``"dask"`` for Dask worker events)."""
    report: Callable[[int, int], None] | None = None
    if channel == "queue" and _QUEUE is not None:
        queue = _QUEUE

        def report(done: int, total: int) -> None:
            queue.put((task.key, done / max(total, 1)))
    elif channel == "dask":
        from distributed import get_worker

        worker = get_worker()

        def report(done: int, total: int) -> None:
            worker.log_event(PROGRESS_TOPIC, {"key": task.key, "frac": done / max(total, 1)})

    t0, c0 = time.perf_counter(), time.process_time()
    one_thread_per_trial()  # a worker runs one trial per core (pool and Dask workers alike)
    result = run_trial(task.config(), task.seed, report, damage=task.damage)
    seconds = time.perf_counter() - t0
    return TaskOutput(task.key, result, seconds, f"{socket.gethostname()}:{os.getpid()}",
                      trial_provenance(seconds), time.process_time() - c0)


def _init_pool_worker(queue: Any, parent: int) -> None:
    """Pool initializer: keep the progress queue; one numba thread per worker process; end
    the worker when the run that started it (pid ``parent``, passed in: the run may have
    ended while this worker was still importing) is gone (``_exit_with_parent``)."""
    global _QUEUE
    _QUEUE = queue
    one_thread_per_trial()
    threading.Thread(target=_exit_with_parent, args=(parent,), daemon=True).start()


def _exit_with_parent(parent: int, period: float = 1.0) -> None:
    """Exit this worker once its parent process has ended (killed, say, with SIGKILL): a
    pool worker waits on its task queue forever otherwise, an orphan holding a core's
    memory. The check is the parent's pid changing (the orphan's new parent)."""
    while os.getppid() == parent:
        time.sleep(period)
    os._exit(1)


def _stop_workers() -> None:
    """Terminate the pool's worker processes at once (the run is stopping): a worker in the
    middle of a trial would otherwise finish it first, and the run wait for it. A trial's
    file is written whole or not at all, so nothing half-written is left."""
    import multiprocessing as mp

    for child in mp.active_children():
        child.terminate()


class Progress:
    """A tqdm bar over trials: finished trials plus the fractions of running ones."""

    def __init__(self, total: int, enabled: bool) -> None:
        self.bar = tqdm(total=total, unit="trial", disable=not enabled or None,
                        desc="trials", bar_format="{desc}: {percentage:3.0f}%|{bar}| "
                        "{n:.1f}/{total} [{elapsed}<{remaining}{postfix}]", smoothing=0.1)
        self.done = 0
        self.running: dict[str, float] = {}
        self.finished_keys: set[str] = set()
        self.lock = threading.Lock()

    def partial(self, key: str, frac: float) -> None:
        with self.lock:
            if key not in self.finished_keys:
                self.running[key] = min(frac, 0.999)

    def forget(self, key: str) -> None:
        """A running trial was lost (its worker died): drop its fraction until it reruns."""
        with self.lock:
            self.running.pop(key, None)

    def finish(self, key: str) -> None:
        with self.lock:
            self.finished_keys.add(key)
            self.running.pop(key, None)
            self.done += 1

    def refresh(self) -> None:
        with self.lock:
            self.bar.n = self.done + sum(self.running.values())
            self.bar.set_postfix_str(f"done {self.done}, running {len(self.running)}",
                                     refresh=False)
        self.bar.refresh()

    def close(self) -> None:
        self.refresh()
        self.bar.close()


def connect(address: str, timeout: float = 5.0) -> Any:
    """A ``distributed.Client`` for ``address``, or a one-line error within ``timeout``."""
    if not ADDRESS.match(address):
        raise SchedulerError(f"--scheduler: {address!r} is not a scheduler address; give "
                             "tcp://HOST:PORT (or tls://, ws://, wss://), e.g. tcp://head:8786")
    try:
        from distributed import Client
    except ImportError:
        raise SchedulerError("--scheduler: needs the 'distributed' package "
                             "(pip install 'patchsort[dist]')") from None
    try:
        return Client(address, timeout=f"{timeout}s", set_as_default=False)
    except (OSError, TimeoutError, ValueError, TypeError) as err:
        reason = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise SchedulerError(f"--scheduler: cannot reach a Dask scheduler at {address!r} "
                             f"({reason[:160]})") from None


def run_tasks(tasks: list[Task], store: Store, *, workers: int = 1, client: Any = None,
              progress: bool = True, allow_mixed_versions: bool = False) -> int:
    """Run ``tasks`` and save each result to ``store`` as it finishes; returns how many ran.

    Args:
        tasks: the trials to run (already filtered to the missing ones).
        store: an opened store.
        workers: local processes (1: in this process); ignored with ``client``.
        client: a ``distributed.Client``: run on its cluster instead.
        progress: show a progress bar on stderr.
        allow_mixed_versions: store results of workers that run another patchsort version
            (by default such a result stops the run with one line).

    Raises:
        OutputError: a worker runs another patchsort version (without
            ``allow_mixed_versions``).
        RunError: pool workers kept dying, or Dask gave up on a trial.
    """
    if not tasks:
        return 0
    tasks = longest_first(tasks)
    where = "dask " + str(client.scheduler.address) if client is not None else (
        f"pool of {workers}" if workers > 1 else "serial")
    store.log(f"{time.strftime('%Y-%m-%dT%H:%M:%S')} {socket.gethostname()} patchsort "
              f"{__version__}: run {len(tasks)} trials on {where}")
    bar = Progress(len(tasks), progress)
    t0 = time.perf_counter()

    def finished(out: TaskOutput, task: Task) -> None:
        theirs = version_of(out.provenance)
        if theirs != __version__ and not allow_mixed_versions:
            raise OutputError(f"a worker ({out.host}) runs patchsort {theirs}, this is "
                              f"patchsort {__version__}; install the same version there, or "
                              "pass --allow-mixed-versions to store its trials anyway")
        store.save(task, out.result, out.provenance)
        bar.finish(task.key)
        bar.refresh()
        store.log(f"trial {task.key} {out.seconds:.2f}s (cpu {out.cpu_seconds:.2f}s) on "
                  f"{out.host}")

    try:
        if client is not None:
            _run_dask(tasks, client, bar, finished)
        elif workers > 1:
            _run_pool(tasks, workers, bar, finished, store.log)
        else:
            for task in tasks:
                def report(done: int, total: int, key: str = task.key) -> None:
                    bar.partial(key, done / max(total, 1))
                    bar.refresh()
                t1, c1 = time.perf_counter(), time.process_time()
                result = run_trial(task.config(), task.seed, report, damage=task.damage)
                seconds = time.perf_counter() - t1
                finished(TaskOutput(task.key, result, seconds, "local",
                                    trial_provenance(seconds), time.process_time() - c1), task)
    finally:
        bar.close()
    store.log(f"ran {len(tasks)} trials in {time.perf_counter() - t0:.2f}s on {where}")
    return len(tasks)


def expected_cost(task: Task) -> float:
    """Rough relative cost of a trial: steps x (robots + the fixed per-step work of ~2
    robots' worth: physics of the pucks, metrics). Only its order matters."""
    cfg = task.config()
    return float(cfg.experiment.steps) * (cfg.robots.count + 2)


def longest_first(tasks: list[Task]) -> list[Task]:
    """Tasks in decreasing expected cost (stable), so that N workers do not end on one long
    trial while the others idle. Results do not depend on the order: each trial is a pure
    function of its config and seed, and is stored under its own key."""
    return sorted(tasks, key=expected_cost, reverse=True)


def _run_pool(tasks: list[Task], workers: int, bar: Progress,
              finished: Callable[[TaskOutput, Task], None], log: Callable[[str], None]) -> None:
    """Run ``tasks`` on a process pool; when a worker process dies (killed, out of memory)
    the pool breaks, so say so in one line, build a new pool and rerun the trials that did
    not finish, at most ``POOL_RESTARTS`` times."""
    left = tasks
    for restart in range(POOL_RESTARTS + 1):
        left = _pool_round(left, workers, bar, finished)
        if not left:
            return
        if restart == POOL_RESTARTS:
            raise RunError(f"pool worker processes died {POOL_RESTARTS + 1} times; "
                           f"{len(left)} trials not run (finished trials are saved; rerun to "
                           "resume)")
        line = (f"a pool worker process died; rerunning the {len(left)} unfinished trials on "
                f"a new pool (restart {restart + 1} of at most {POOL_RESTARTS})")
        print(f"warning: {line}", file=sys.stderr)
        log(line)


def _pool_round(tasks: list[Task], workers: int, bar: Progress,
                finished: Callable[[TaskOutput, Task], None]) -> list[Task]:
    """One pool's life: the tasks left unfinished because the pool broke (none if it did
    not). A fresh progress queue per pool: a killed worker may have held the old one's lock."""
    import multiprocessing as mp
    import queue as queue_mod

    ctx = mp.get_context("spawn")
    q = ctx.Queue()
    lost: list[Task] = []

    def drain() -> None:
        while True:
            try:
                key, frac = q.get_nowait()
            except (queue_mod.Empty, OSError, EOFError, ValueError):
                return
            bar.partial(key, frac)

    with ProcessPoolExecutor(max_workers=min(workers, len(tasks)), mp_context=ctx,
                             initializer=_init_pool_worker, initargs=(q, os.getpid())) as pool:
        pending: dict[Future[TaskOutput], Task] = {
            pool.submit(execute_task, t, "queue"): t for t in tasks}
        try:
            while pending:
                done, _ = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
                drain()
                if any(isinstance(f.exception(), BrokenProcessPool) for f in done):
                    wait(pending, timeout=60)  # the broken pool fails every pending future
                    done = {f for f in pending if f.done()}
                for fut in done:
                    task = pending.pop(fut)
                    if isinstance(fut.exception(), BrokenProcessPool):
                        lost.append(task)
                    else:
                        finished(fut.result(), task)
                if lost:
                    lost.extend(pending.values())  # (none, unless the pool hung)
                    break
                bar.refresh()
        except BaseException:  # Ctrl-C or a failed trial: finished trials are already saved
            pool.shutdown(wait=False, cancel_futures=True)
            _stop_workers()
            raise
    for task in lost:
        bar.forget(task.key)
    q.close()
    return lost


def _run_dask(tasks: list[Task], client: Any, bar: Progress,
              finished: Callable[[TaskOutput, Task], None]) -> None:
    import hashlib

    from distributed import as_completed

    def on_event(event: Any) -> None:
        msg = event[1] if isinstance(event, tuple) else event
        if isinstance(msg, dict) and "key" in msg:
            bar.partial(str(msg["key"]), float(msg["frac"]))
            bar.refresh()

    try:
        if not client.scheduler_info().get("workers"):
            print(f"note: the scheduler {client.scheduler.address} has no workers yet; the "
                  "trials start when workers join", file=sys.stderr)
        client.subscribe_topic(PROGRESS_TOPIC, on_event)
    except Exception:  # noqa: BLE001 - progress is a nicety; trials still run
        pass
    by_future = {}
    for t in tasks:
        what = f"{t.config_toml}{t.seed}" + (" damage" if t.damage else "")
        digest = hashlib.sha1(what.encode()).hexdigest()[:12]
        fut = client.submit(execute_task, t, "dask", key=f"patchsort-{t.key}-{digest}")
        by_future[fut] = t
    try:
        for fut in as_completed(list(by_future), loop=client.loop):
            try:
                out = fut.result()
            except Exception as err:
                if type(err).__name__ != "KilledWorker":
                    raise
                raise RunError(f"Dask gave up on trial {by_future[fut].key}: the workers "
                               "running it died too often (finished trials are saved; rerun "
                               "to resume)") from None
            finished(out, by_future[fut])
    finally:
        try:
            client.unsubscribe_topic(PROGRESS_TOPIC)
        except Exception:  # noqa: BLE001
            pass
        for fut in by_future:
            fut.release()
