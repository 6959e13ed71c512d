"""``patchsort report DIR``: rebuild tables, figures and report.md from stored trials alone."""

from __future__ import annotations

import argparse
from pathlib import Path

from patchsort.reports.build import build_report

HELP = "rebuild trials.csv, summary.csv, the figures and report.md of a results folder"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("folder", metavar="DIR", help="a folder written by reproduce, sweep, "
                   "compare or bench --stability")


def run(args: argparse.Namespace) -> int:
    out = Path(args.folder)
    data = build_report(out)
    if "stability" in data:
        kept = data["stability"]["controllers"]
        print(f"report: {out / 'report.md'} (stability of "
              + ", ".join(f"{c} {s['completion']['mean']:.1f} %" for c, s in kept.items())
              + ")")
        return 0
    if "comparison" in data:
        comp = data["comparison"]
        print(f"report: {out / 'report.md'} ({len(comp.controllers)} controllers compared, "
              f"ranked {', '.join(r.controller for r in comp.ranking)})")
        return 0
    done = sum(c.verdict == "reproduced" for c in data["claims"])
    tested = sum(c.verdict != "not tested" for c in data["claims"])
    print(f"report: {out / 'report.md'} ({done} of {tested} tested claims reproduced)")
    return 0
