"""``patchsort bench``: speed figures, every one measured in this one run beside its reference.

Without a part flag: the step table (``patchsort.bench.steps``). ``--env``, ``--camera``,
``--localmap`` and ``--video`` measure one part instead (``patchsort.bench.<part>``), and
``--stability`` runs the stability benchmark. The parts are flags of one exclusive group, as
``--env`` and ``--stability`` were before them: each flag names what it measures, argparse
refuses two at once, and ``--quick``, ``--repeats`` and ``--steps`` mean the same for all.
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import time
from collections.abc import Callable
from typing import Protocol, TypeVar

from patchsort.bench.steps import BenchPlan, format_table, run_bench
from patchsort.bench.timing import machine
from patchsort.config import ConfigError

HELP = ("measure simulator speed against the physics ceiling and the Enki peer (or one part: "
        "--env, --camera, --localmap, --video); with --stability, how well a sorted table "
        "stays sorted")

#: the parts measured instead of the step table, as flags: what each measures
PARTS = {
    "env": "the environment's speed (needs the rl extra): env step against Simulation.step, "
           "PettingZoo's performance_benchmark, vector envs of 1, 8 and 32 copies",
    "camera": "a robot frame's cost (render + percept) at 80 x 60 to 320 x 240 with 30 and "
              "300 pucks, against a physics step",
    "localmap": "the local-map kernel's and VFH+'s cost per robot frame, against vision's",
    "video": "what recording (run with and without --video) and the live viewer cost "
             "(needs the viz extra)",
}


class _Plan(Protocol):
    repeats: int


P = TypeVar("P", bound=_Plan)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quick", action="store_true", help="a small plan (under a minute)")
    p.add_argument("--repeats", type=int, help="repetitions per figure (default 5; quick 3)")
    p.add_argument("--steps", type=int, help="control steps per repetition (default 2000; "
                   "with --env 300; with --video per run; with --stability per trial, default "
                   "4000)")
    what = p.add_mutually_exclusive_group()
    for part, about in PARTS.items():
        what.add_argument(f"--{part}", action="store_true",
                          help=f"instead of the step table: {about}")
    what.add_argument("--stability", action="store_true",
                      help="the stability benchmark instead, a resumable experiment "
                      "(commands/stability.py): completion after --steps from the sorted "
                      "layout, and the behaviours that take pucks out of clusters")
    from patchsort.commands.stability import add_arguments as add_stability

    add_stability(p.add_argument_group("with --stability"))


def run(args: argparse.Namespace) -> int:
    if args.stability:
        return _run_stability(args)
    from patchsort.commands.stability import given_flag

    flag = given_flag(args)
    if flag is not None:
        raise ConfigError(f"{flag}: only with --stability")
    for flag, value in (("--repeats", args.repeats), ("--steps", args.steps)):
        if value is not None and value < 1:
            raise ConfigError(f"{flag}: must be at least 1")
    part = next((name for name in PARTS if getattr(args, name)), None)
    t0 = time.perf_counter()
    if part is None:
        title, lines = _steps(args)
    else:
        title, lines = PART_RUNNERS[part](args)
        title = f"--{part} ({'quick' if args.quick else 'full'}; {title})"
    print(f"patchsort bench {title} on {machine()}, {time.strftime('%Y-%m-%d')}")
    print()
    print("\n".join(lines))
    print(f"\n(bench took {time.perf_counter() - t0:.0f} s)")
    return 0


def _progress(what: str) -> None:
    print(f"measuring {what} ...", file=sys.stderr, flush=True)


def _sized(plan: P, args: argparse.Namespace, part: str | None = None) -> P:
    """``plan`` with ``--repeats`` applied; ``part``: a part without steps, which refuses
    ``--steps`` (the others apply it themselves)."""
    if args.repeats is not None:
        plan.repeats = args.repeats
    if part is not None and args.steps is not None:
        raise ConfigError(f"--steps: not used with --{part} (it times calls on trial "
                          "states; --quick gives a small plan)")
    return plan


def _steps(args: argparse.Namespace) -> tuple[str, list[str]]:
    """The step table: physics ceiling, full SEEKER, its split, Enki, scaling, start-up."""
    plan = _sized(BenchPlan.quick() if args.quick else BenchPlan(), args)
    plan.steps = args.steps or plan.steps
    figures, split, ratios, floor = run_bench(plan, _progress)
    return (f"({'quick' if args.quick else 'full'}; {plan.repeats} repetitions, "
            f"{plan.steps} steps each)", [format_table(figures, split, ratios, floor)])


def _env(args: argparse.Namespace) -> tuple[str, list[str]]:
    """The environment against the simulation it wraps."""
    try:
        from patchsort.bench.env import EnvPlan, run_env_bench
    except ImportError as err:
        raise ConfigError(f"--env: needs the rl extra ({err.name} is missing): "
                          "pip install 'patchsort[rl]'") from None
    plan = _sized(EnvPlan.quick() if args.quick else EnvPlan(), args)
    plan.steps = args.steps or plan.steps
    return (f"{plan.repeats} repetitions, {plan.steps} steps each; SEEKER, 3 robots, "
            "160 x 120", run_env_bench(plan, _progress))


def _camera(args: argparse.Namespace) -> tuple[str, list[str]]:
    """A robot frame's cost by resolution and puck count, against a physics step."""
    from patchsort.bench.camera import CameraPlan, run_camera_bench

    plan = _sized(CameraPlan.quick() if args.quick else CameraPlan(), args, "camera")
    return (f"{plan.repeats} repetitions of {plan.calls} calls on {plan.states} states",
            run_camera_bench(plan, _progress))


def _localmap(args: argparse.Namespace) -> tuple[str, list[str]]:
    """The local-map kernel and VFH+ per robot frame, against vision."""
    from patchsort.bench.localmap import LocalMapPlan, run_localmap_bench

    plan = _sized(LocalMapPlan.quick() if args.quick else LocalMapPlan(), args, "localmap")
    return (f"{plan.repeats} repetitions of {plan.calls} calls on {plan.states} states",
            run_localmap_bench(plan, _progress))


def _video(args: argparse.Namespace) -> tuple[str, list[str]]:
    """Recording and the live viewer."""
    missing = [m for m in ("imageio_ffmpeg", "pygame") if importlib.util.find_spec(m) is None]
    if missing:
        raise ConfigError(f"--video: needs the viz extra ({missing[0]} is missing): "
                          "pip install 'patchsort[viz]'")
    from patchsort.bench.video import VideoPlan, run_video_bench
    from patchsort.cli import main

    plan = _sized(VideoPlan.quick() if args.quick else VideoPlan(), args)
    plan.steps = args.steps or plan.steps
    lines = run_video_bench(plan, main, _progress)  # it times the real `patchsort run`
    return (f"{plan.repeats} repetitions of {plan.steps} steps; {plan.controller}, "
            f"{plan.robots} robots, {plan.frames} viewer frames", lines)


#: how each part flag is measured: (the title's details, the report's lines)
PART_RUNNERS: dict[str, Callable[[argparse.Namespace], tuple[str, list[str]]]] = {
    "env": _env, "camera": _camera, "localmap": _localmap, "video": _video}


def _run_stability(args: argparse.Namespace) -> int:
    """``patchsort bench --stability``: the speed bench's own flags do not apply."""
    for flag, given in (("--quick", args.quick), ("--repeats", args.repeats is not None)):
        if given:
            raise ConfigError(f"{flag}: not used with --stability")
    from patchsort.commands.stability import run as run_stability

    return run_stability(args)
