"""Run an experiment's missing trials into a store folder: what the commands call.

Only the trials: the commands rebuild the report afterwards (``reports.build``), so nothing
in ``experiments`` depends on the reports that read its stores. The order matters for
"nothing stored is touched by bad input": the folder and its manifest are checked
(read-only) and the scheduler is reached before anything is written.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from patchsort._version import __version__
from patchsort.experiments.grid import ExperimentSpec
from patchsort.experiments.provenance import UNKNOWN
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


def mixed_versions_problem(versions: Mapping[str, int], mine: str) -> str | None:
    """Why adding trials of patchsort ``mine`` to a store holding ``versions`` (version ->
    trials) would mix versions, in words; None when every stored trial is of ``mine``."""
    other = {v: n for v, n in versions.items() if v != mine}
    if not other:
        return None
    held = ", ".join(f"{n} of {'an unknown version (legacy files)' if v == UNKNOWN else v}"
                     for v, n in sorted(other.items()))
    return f"holds trials of another patchsort version ({held}); this is patchsort {mine}"


def run_experiment(spec: ExperimentSpec, out: Path, *, workers: int | None = None,
                   scheduler: str | None = None, progress: bool = True,
                   allow_mixed_versions: bool = False) -> dict[str, int]:
    """Run the experiment's missing trials into ``out``.

    Args:
        spec: the experiment.
        out: the store folder (created; resumed if it holds this experiment).
        workers: local worker processes (default: all cores); unused with ``scheduler``.
        scheduler: address of a running Dask scheduler to run the trials on.
        progress: show a progress bar.
        allow_mixed_versions: add trials to a store that holds trials of another patchsort
            version (refused by default: results of two versions of the physics would mix
            in one report).

    Returns:
        Counts: ``total`` trials, ``stored`` before the run, ``ran`` now.

    Raises:
        OutputError: the folder cannot hold this experiment, is in use, or holds trials of
            another version (without ``allow_mixed_versions``).
    """
    tasks = spec.tasks()
    check_store(out, spec)
    client: Any = connect(scheduler) if scheduler else None
    try:
        with Store(out).open(spec) as store:
            scan = store.scan(tasks)  # bad files are quarantined here, and rerun
            done = scan.done
            todo = [t for t in tasks if t.key not in done]
            problem = mixed_versions_problem(scan.versions, __version__)
            if todo and problem and not allow_mixed_versions:
                raise OutputError(f"--out: {out} {problem}; pass --allow-mixed-versions to "
                                  "add trials anyway, or use another folder")
            if progress and done:
                print(f"resuming: {len(done)} of {len(tasks)} trials already in {out}",
                      file=sys.stderr)
            ran = run_tasks(todo, store, workers=workers or default_workers(), client=client,
                            progress=progress, allow_mixed_versions=allow_mixed_versions)
    finally:
        if client is not None:
            client.close()
    return {"total": len(tasks), "stored": len(done), "ran": ran}
