"""``patchsort bench --stability``: the stability benchmark's flags, run and tables.

The flags build a ``StabilityPlan`` (``experiments.stability``), whose spec runs like any
experiment's (``commands.experiment.run_and_report``): into the store folder ``--out``,
resumed if it holds this benchmark, on the local pool (``--workers``) or a Dask cluster
(``--scheduler``); then the tables are printed and written (``report.md``,
``stability.json``). ``commands.bench`` owns the ``--stability`` switch and ``--steps``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from patchsort.commands.common import own_sets
from patchsort.config import ConfigError
from patchsort.experiments.flags import add_run_flags, name_list, run_options, whole
from patchsort.experiments.grid import ExperimentSpec, check_axes
from patchsort.experiments.placement import PLACEMENTS
from patchsort.experiments.runner import default_workers
from patchsort.experiments.stability import StabilityPlan

#: the benchmark's flags, by attribute name (``bench`` refuses them without --stability)
FLAGS = ("seeds", "robots", "controllers", "layout", "robot_placement", "set", "out",
         "seed_base", "workers", "scheduler", "quiet", "allow_mixed_versions")
#: fields the benchmark's own flags set: --set may not set them behind the flags' back
OWN = {"controller.name": "--controllers", "robots.count": "--robots",
       "experiment.steps": "--steps", "experiment.seed": "--seed-base"}
DEFAULT_OUT = "results/stability"


def add_arguments(p: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    """The benchmark's flags (read as text, checked by ``spec_from_args``); ``--steps`` is
    the bench command's own."""
    p.add_argument("--seeds", metavar="N", help="seeds per controller (default 10)")
    p.add_argument("--robots", metavar="N", help="robots per trial (default 3)")
    p.add_argument("--controllers", metavar="A,B", help="default seeker,proximal")
    p.add_argument("--layout", metavar="NAME|FILE", help="starting layout (default sorted)")
    p.add_argument("--robot-placement", metavar="HOW", help="clear (default: seeded, clear "
                   "of the pucks) or random (the simulator's, which ignores pucks)")
    p.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                   help="override any other config field (repeatable)")
    p.add_argument("--out", metavar="DIR", help=f"results folder (default {DEFAULT_OUT}; "
                   "resumed if it holds this benchmark): trials, report.md, stability.json")
    add_run_flags(p)


def given_flag(args: argparse.Namespace) -> str | None:
    """The first of the benchmark's flags given on the command line, as ``--name``."""
    given = [f for f in FLAGS if getattr(args, f, None) not in (None, [], False)]
    return "--" + given[0].replace("_", "-") if given else None


def spec_from_args(args: argparse.Namespace) -> ExperimentSpec:
    """The checked experiment the flags describe; bad values raise ``ConfigError``."""
    placement = (args.robot_placement or "clear").strip()
    if placement not in PLACEMENTS:
        raise ConfigError(f"--robot-placement: must be clear or random (got {placement!r})")
    sets = own_sets(args, OWN, "in the stability benchmark")
    plan = StabilityPlan(
        controllers=name_list(args.controllers, "--controllers") or ("seeker", "proximal"),
        seeds=whole(args.seeds, "--seeds", 1, 100_000) or 10,
        steps=whole(args.steps, "--steps") or 4000,
        robots=whole(args.robots, "--robots", 1, 64) or 3, layout=args.layout or "sorted",
        placement=placement, sets=sets,
        seed_base=whole(args.seed_base, "--seed-base", 0, 2**62) or 0)
    spec = plan.spec()  # the layout and --set fields are checked here
    check_axes(spec.base, list(spec.axes), {"controller.name": "--controllers"})
    return spec


def run(args: argparse.Namespace) -> int:
    """Run the benchmark the flags describe into its store; print the tables."""
    from patchsort.commands.experiment import run_and_report  # matplotlib: not for the flags

    spec = spec_from_args(args)
    options = run_options(args)
    out = Path(args.out or DEFAULT_OUT)
    t0 = time.perf_counter()
    counts, data = run_and_report(spec, out, options)
    workers = options["workers"] or default_workers()
    where = options["scheduler"] or f"{workers} worker{'s' if workers != 1 else ''}"
    print()
    print(data["tables"])
    print(f"\n({counts['ran']} trials in {time.perf_counter() - t0:.0f} s on {where}; every "
          f"number: {out / 'stability.json'})")
    return 0
