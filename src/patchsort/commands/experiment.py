"""What the experiment commands share: run a spec into its store, then rebuild the report.

``reproduce``, ``sweep``, ``compare`` and ``bench --stability`` differ only in the spec they
build; the run (resumable, on a pool or Dask: ``experiments.runner``) and the report that
follows (``reports.build``) are the same, and live here rather than in the runner, so
that the experiment engine never imports the reports.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from patchsort.experiments.grid import ExperimentSpec
from patchsort.experiments.runner import run_experiment
from patchsort.reports.build import build_report


def run_and_report(spec: ExperimentSpec, out: Path, options: dict[str, Any]
                   ) -> tuple[dict[str, int], dict[str, Any]]:
    """Run ``spec``'s missing trials into ``out`` (``options``: ``flags.run_options``),
    then rebuild its report; print the one-line summary of the run.

    Returns:
        The run's counts (``run_experiment``) and what the report's writer returned.
    """
    counts = run_experiment(spec, out, **options)
    data = build_report(out)
    print(f"{counts['ran']} trials run, {counts['stored']} already stored, "
          f"{counts['total']} in all -> {out / 'report.md'}")
    return counts, data
