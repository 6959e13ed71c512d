"""``patchsort compare``: every registered controller over robot counts, with seeds, in one
report.

``patchsort compare --out results/compare`` runs each controller of the registry
(``controller_names()``: the built-in ones and any plugin) with 2, 3, 4 and 5 robots, 10
seeds of 20,000 steps each, into the same resumable store as ``sweep`` and ``reproduce``
(on the local pool, or on Dask with ``--scheduler``), then writes the comparison report
(``patchsort.reports.compare``): completion over time with 95 % bands, the four metrics with
95 % intervals, Holm-corrected one-sided Mann-Whitney tests and a ranking. A command of its
own rather than a ``sweep`` preset, because its store is written up with another report,
and the manifest records that (``report = "compare"``), so ``patchsort report`` rebuilds the
right one and a comparison never resumes into a sweep's folder.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from patchsort.commands import common
from patchsort.commands.experiment import run_and_report
from patchsort.config import Config, ConfigError
from patchsort.control.registry import controller_names
from patchsort.experiments.comparison import ROBOTS, SEEDS, STEPS, compare_spec
from patchsort.experiments.flags import add_run_flags, int_list, name_list, run_options, whole
from patchsort.experiments.grid import check_axes

HELP = ("run every registered controller over robot counts with seeds and write a "
        "comparison report (intervals, pairwise tests, ranking); resumable")
#: fields the comparison's own flags set: --set may not set them behind the flags' back
OWN = {"controller.name": "--controllers", "robots.count": "--robots",
       "experiment.steps": "--steps", "experiment.seed": "--seed-base"}


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--controllers", metavar="LIST", help="controllers to compare, e.g. "
                   "wander,seeker (default: every registered one)")
    p.add_argument("--robots", metavar="LIST", help="robot counts (default "
                   + ",".join(map(str, ROBOTS)) + ")")
    p.add_argument("--seeds", metavar="N", help=f"trials (seeds) per cell (default {SEEDS})")
    p.add_argument("--steps", metavar="N", help=f"control steps per trial (default {STEPS})")
    p.add_argument("--config", metavar="FILE", help="base TOML config (default: the paper's)")
    p.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                   help="override a base config field (repeatable), e.g. "
                   "--set metrics.rule=distance")
    p.add_argument("--out", default="results/compare", metavar="DIR",
                   help="results folder (default results/compare; resumed)")
    add_run_flags(p)


def base_config(args: argparse.Namespace) -> Config:
    """The base config (file or the paper's) with ``--set`` applied, checked."""
    return common.base_config(args, OWN, "in a comparison")


def controllers(text: str | None) -> tuple[str, ...]:
    """The ``--controllers`` list, or every registered controller; at least two."""
    names = name_list(text, "--controllers") or tuple(controller_names())
    if len(names) < 2:
        raise ConfigError(f"--controllers: give at least two controllers to compare (got "
                          f"{', '.join(names) or 'none'}; registered: "
                          f"{', '.join(controller_names())})")
    return names


def run(args: argparse.Namespace) -> int:
    spec = compare_spec(
        controllers(args.controllers),
        robots=int_list(args.robots, "--robots", 1, 64) or ROBOTS,
        seeds=whole(args.seeds, "--seeds", 1, 100_000) or SEEDS,
        steps=whole(args.steps, "--steps", 1) or STEPS,
        base=base_config(args),
        seed_base=whole(args.seed_base, "--seed-base", 0, 2**62) or 0)
    check_axes(spec.base, list(spec.axes),
               {"controller.name": "--controllers", "robots.count": "--robots"})
    options = run_options(args)
    out = Path(args.out)
    run_and_report(spec, out, options)
    return 0
