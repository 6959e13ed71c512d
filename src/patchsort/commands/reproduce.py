"""``patchsort reproduce``: the paper's experiment, its figures 5-7 and a report, resumable.

Runs PROXIMAL and SEEKER with 2, 3, 4 and 5 robots, 5 trials each of 60,000 steps (flags
change any of these), writes one file per finished trial under ``OUT/trials/``, then the
tables, figures and ``report.md``. Rerunning the same command in the same folder runs only
the missing trials.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from patchsort.commands.experiment import run_and_report
from patchsort.experiments.flags import add_run_flags, int_list, name_list, run_options, whole
from patchsort.experiments.grid import check_axes
from patchsort.experiments.paper import PAPER, QUICK, paper_spec

HELP = ("run the paper's experiment (PROXIMAL vs SEEKER, 2-5 robots) and write figures 5-7 "
        "and a report")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", metavar="DIR", help="results folder (default results/paper, or "
                   "results/quick with --quick); resumed if it holds this experiment")
    p.add_argument("--trials", metavar="N", help=f"trials per cell (default {PAPER.trials})")
    p.add_argument("--steps", metavar="N", help=f"control steps per trial (default {PAPER.steps})")
    p.add_argument("--robots", metavar="LIST", help="robot counts (default 2,3,4,5)")
    p.add_argument("--controllers", metavar="LIST", help="controllers (default proximal,seeker)")
    p.add_argument("--quick", action="store_true",
                   help=f"a first look: {QUICK.trials} trials of {QUICK.steps} steps per cell "
                   "(about 75 seconds on 2 cores); other flags still apply")
    add_run_flags(p)


def run(args: argparse.Namespace) -> int:
    preset = QUICK if args.quick else PAPER
    preset = dataclasses.replace(
        preset,
        trials=whole(args.trials, "--trials", 1, 100_000) or preset.trials,
        steps=whole(args.steps, "--steps", 1) or preset.steps,
        robots=int_list(args.robots, "--robots", 1, 64) or preset.robots,
        controllers=name_list(args.controllers, "--controllers") or preset.controllers,
        seed_base=whole(args.seed_base, "--seed-base", 0, 2**62) or 0)
    options = run_options(args)
    spec = paper_spec(preset)
    check_axes(spec.base, list(spec.axes),
               {"controller.name": "--controllers", "robots.count": "--robots"})
    out = Path(args.out or ("results/quick" if args.quick else "results/paper"))
    run_and_report(spec, out, options)
    return 0
