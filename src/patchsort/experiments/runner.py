"""Run an experiment into a store folder, then rebuild its report: what the commands call.

The order matters for "nothing stored is touched by bad input": the folder and its
manifest are checked (read-only) and the scheduler is reached before anything is written.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any

from patchsort.experiments.grid import ExperimentSpec
from patchsort.experiments.store import MANIFEST, Store, check_out_dir, manifest_difference
from patchsort.experiments.sweep import connect, run_tasks
from patchsort.outputs import OutputError


def default_workers() -> int:
    """All cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def check_store(out: Path, spec: ExperimentSpec, flag: str = "--out") -> None:
    """Refuse (read-only) a folder that is a file, holds other files or another experiment."""
    check_out_dir(out, flag)
    if (out / MANIFEST).is_file():
        diff = manifest_difference(Store(out).manifest(), spec.manifest())
        if diff is not None:
            raise OutputError(f"{flag}: {out} holds a different experiment ({diff}); "
                              "use another folder")


def run_experiment(spec: ExperimentSpec, out: Path, *, workers: int | None = None,
                   scheduler: str | None = None, progress: bool = True,
                   report: bool = True) -> dict[str, int]:
    """Run the experiment's missing trials into ``out`` and rebuild the report.

    Args:
        spec: the experiment.
        out: the store folder (created; resumed if it holds this experiment).
        workers: local worker processes (default: all cores); unused with ``scheduler``.
        scheduler: address of a running Dask scheduler to run the trials on.
        progress: show a progress bar.
        report: rebuild tables, figures and ``report.md`` afterwards.

    Returns:
        Counts: ``total`` trials, ``stored`` before the run, ``ran`` now.
    """
    tasks = spec.tasks()
    check_store(out, spec)
    client: Any = connect(scheduler) if scheduler else None
    try:
        with Store(out).open(spec) as store:
            done = store.finished(tasks)
            todo = [t for t in tasks if t.key not in done]
            if progress and done:
                print(f"resuming: {len(done)} of {len(tasks)} trials already in {out}",
                      file=sys.stderr)
            ran = run_tasks(todo, store, workers=workers or default_workers(), client=client,
                            progress=progress)
            if client is not None:
                client.close()
                client = None
            if report:
                from patchsort.report import build_report

                build_report(out)
    finally:
        if client is not None:
            client.close()
    return {"total": len(tasks), "stored": len(done), "ran": ran}
