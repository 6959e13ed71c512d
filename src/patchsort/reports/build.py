"""Rebuild a store folder's report from its trials alone: what ``patchsort report`` and the
experiment commands call after a run.

``build_report(folder)`` reads ``experiment.json`` and ``trials/*.json``, (re)writes
``trials.csv`` and ``summary.csv`` (every kind of store has them), then the report the
manifest's ``report`` kind asks for: ``paper`` (``reports.paper``), ``compare``
(``reports.compare``) or ``stability`` (``reports.stability``). This is the one module
that knows every kind, so that no report imports another. A trial file that does not parse
or check is quarantined as the store is read (``Store.load``), and left out.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from patchsort.experiments.provenance import version_lines
from patchsort.experiments.store import Store
from patchsort.experiments.summary import cells, summary_csv_text, trials_csv_text
from patchsort.outputs import OutputError, atomic_write
from patchsort.reports.compare import write_comparison
from patchsort.reports.paper import write_paper
from patchsort.reports.stability import write_stability


def build_report(folder: str | Path) -> dict[str, Any]:
    """Rewrite every table, figure and the report of a store folder from its trials.

    Returns:
        What the kind's writer returns: for the paper's, the plotted data per figure
        (``fig5``, ``fig6``, ``fig7a``, ``fig7b``, ``completion``) and the ``claims``; for a
        comparison, ``comparison`` too (``reports.compare.write_comparison``); for the
        stability benchmark, ``stability`` and ``tables`` (``reports.stability``).

    Raises:
        OutputError: the folder is not a results folder or holds no finished trial.
    """
    root = Path(folder)
    if not root.is_dir():
        raise OutputError(f"{root}: no such results folder")
    store = Store(root)
    spec = store.spec()
    trials = store.load()
    if not trials:
        raise OutputError(f"{root}: no finished trials yet; run the experiment first")
    names = spec.group_names
    cell_list = cells(trials, names)
    atomic_write(root / "trials.csv", trials_csv_text(trials, names))
    atomic_write(root / "summary.csv", summary_csv_text(cell_list, names))
    versions = version_lines(t.provenance for t in trials)
    if spec.report == "compare":
        return write_comparison(root, spec, cell_list, len(trials), versions)
    if spec.report == "stability":
        return write_stability(root, spec, trials, versions)
    return write_paper(root, spec, trials, cell_list, versions)
