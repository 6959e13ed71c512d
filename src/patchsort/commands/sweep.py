"""``patchsort sweep``: any base config over a grid of field values, with seeds, resumable.

``patchsort sweep --config base.toml --grid robots=2,3,4,5 --grid
controller.colour_back_up.tau_match=0.2,0.25 --trials 20 --out DIR`` runs every combination
``--trials`` times into the same kind of store as ``reproduce`` and writes the same tables,
figures and report (the paper's claims are evaluated when only controller and robots vary).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from patchsort.commands.common import load_config, with_sets
from patchsort.commands.experiment import run_and_report
from patchsort.config import Config, parse_sets
from patchsort.experiments.flags import add_run_flags, run_options, whole
from patchsort.experiments.grid import ExperimentSpec, check_axes, parse_grid

HELP = "run a base config over a grid of values (--grid FIELD=V1,V2) with seeds; resumable"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", metavar="FILE", help="base TOML config (default: the paper's)")
    p.add_argument("--grid", action="append", default=[], metavar="FIELD=V1,V2,...",
                   help="a grid axis (repeatable); robots = robots.count, "
                   "controller = controller.name")
    p.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                   help="override a base config field (repeatable)")
    p.add_argument("--trials", metavar="N", help="trials per grid cell (default 5)")
    p.add_argument("--steps", metavar="N", help="control steps per trial (experiment.steps)")
    p.add_argument("--out", required=True, metavar="DIR", help="results folder (resumed)")
    add_run_flags(p)


def base_config(args: argparse.Namespace) -> Config:
    """The base config file (or the paper's) with ``--set`` and ``--steps`` applied."""
    config = load_config(args.config) if args.config else Config.paper()
    overrides = parse_sets(args.set)
    steps = whole(args.steps, "--steps", 1)
    if steps is not None:
        overrides["experiment.steps"] = steps
    return with_sets(config, overrides)


def run(args: argparse.Namespace) -> int:
    trials = whole(args.trials, "--trials", 1, 100_000) or 5
    seed_base = whole(args.seed_base, "--seed-base", 0, 2**62) or 0
    options = run_options(args)
    base = base_config(args)
    axes = parse_grid(args.grid)
    check_axes(base, axes)
    spec = ExperimentSpec(base_toml=base.to_toml(), axes=tuple(axes), trials=trials,
                          seed_base=seed_base)
    out = Path(args.out)
    run_and_report(spec, out, options)
    return 0
