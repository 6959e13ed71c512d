"""``patchsort bench``: the speed table, every figure measured in this one run."""

from __future__ import annotations

import argparse
import sys
import time

from patchsort.bench.steps import BenchPlan, format_table, machine, run_bench
from patchsort.config import ConfigError

HELP = ("measure simulator speed against the physics ceiling and the Enki peer; with "
        "--stability, how well a sorted table stays sorted")

#: flags of the stability benchmark (``patchsort.stability``), by attribute name
STABILITY_FLAGS = ("seeds", "robots", "controllers", "layout", "robot_placement", "set",
                   "workers", "out")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quick", action="store_true", help="a small plan (under a minute)")
    p.add_argument("--repeats", type=int, help="repetitions per figure (default 5; quick 3)")
    p.add_argument("--steps", type=int, help="control steps per repetition (default 2000; "
                   "with --stability per trial, default 4000)")
    p.add_argument("--env", action="store_true",
                   help="the environment's speed instead (needs the rl extra): env step "
                   "against Simulation.step, PettingZoo's performance_benchmark, vector envs "
                   "of 1, 8 and 32 copies")
    p.add_argument("--stability", action="store_true",
                   help="the stability benchmark instead (benchmarks/stability.py): "
                   "completion after --steps from the sorted layout, and the behaviours "
                   "that take pucks out of clusters")
    from patchsort.stability import add_arguments as add_stability

    add_stability(p.add_argument_group("with --stability"), steps=False)


def run(args: argparse.Namespace) -> int:
    if args.stability:
        return _run_stability(args)
    if args.env:
        return _run_env(args)
    given = [f for f in STABILITY_FLAGS if getattr(args, f) not in (None, [])]
    if given:
        flag = "--" + given[0].replace("_", "-")
        raise ConfigError(f"{flag}: only with --stability")
    plan = BenchPlan.quick() if args.quick else BenchPlan()
    if args.repeats is not None:
        if args.repeats < 1:
            raise ConfigError("--repeats: must be at least 1")
        plan.repeats = args.repeats
    if args.steps is not None:
        if args.steps < 1:
            raise ConfigError("--steps: must be at least 1")
        plan.steps = args.steps
    t0 = time.perf_counter()
    figures, split, ratios = run_bench(plan, lambda s: print(f"measuring {s} ...",
                                                              file=sys.stderr, flush=True))
    print(f"patchsort bench ({'quick' if args.quick else 'full'}; {plan.repeats} repetitions, "
          f"{plan.steps} steps each) on {machine()}, {time.strftime('%Y-%m-%d')}")
    print()
    print(format_table(figures, split, ratios))
    print(f"\n(bench took {time.perf_counter() - t0:.0f} s)")
    return 0


def _run_env(args: argparse.Namespace) -> int:
    """``patchsort bench --env``: the environment against the simulation it wraps."""
    try:
        from patchsort.bench.env import EnvPlan, run_env_bench
    except ImportError as err:
        raise ConfigError(f"--env: needs the rl extra ({err.name} is missing): "
                          "pip install 'patchsort[rl]'") from None
    plan = EnvPlan.quick() if args.quick else EnvPlan()
    if args.repeats is not None:
        plan.repeats = max(1, args.repeats)
    if args.steps is not None:
        plan.steps = max(1, args.steps)
    t0 = time.perf_counter()
    lines = run_env_bench(plan, lambda s: print(f"measuring {s} ...", file=sys.stderr,
                                                flush=True))
    print(f"patchsort bench --env ({'quick' if args.quick else 'full'}; {plan.repeats} "
          f"repetitions, {plan.steps} steps each; SEEKER, 3 robots, 160 x 120) on "
          f"{machine()}, {time.strftime('%Y-%m-%d')}")
    print()
    print("\n".join(lines))
    print(f"\n(bench took {time.perf_counter() - t0:.0f} s)")
    return 0


def _run_stability(args: argparse.Namespace) -> int:
    """``patchsort bench --stability``: the speed bench's own flags do not apply."""
    for flag, value in (("--quick", args.quick), ("--repeats", args.repeats)):
        if value:
            raise ConfigError(f"{flag}: not used with --stability")
    from patchsort.stability import run_from_args

    return run_from_args(args)
