"""``patchsort view``: watch one seeded trial live in a window (needs the ``viz`` extra).

pygame is imported only when the command runs, so the rest of the command line works
without it; a missing pygame or display ends with one line saying what to install or set.
"""

from __future__ import annotations

import argparse
import sys

from patchsort.commands.common import add_config_flags, config_from_args
from patchsort.config import ConfigError

HELP = "watch a trial live: the table, a robot's camera view and the sorting progress"

KEYS = ("keys: space pause, right arrow one step, +/- speed, tab or click select a robot, "
        "s screenshot, r restart with the next seed, q or escape quit")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.epilog = KEYS
    add_config_flags(p, steps=False)
    p.add_argument("--scale", type=float, default=4.0, metavar="PX",
                   help="table pixels per cm (default 4); the window can also be resized")
    p.add_argument("--fps", type=float, default=30.0, help="frames per second (default 30)")
    p.add_argument("--speed", type=int, default=1, metavar="N",
                   help="simulation steps per frame at the start (default 1; +/- change it)")
    p.add_argument("--screenshots", default=".", metavar="DIR",
                   help="folder for screenshots taken with s (default: here)")
    p.add_argument("--max-frames", type=int, metavar="N",
                   help="quit after N frames (for demos and tests)")


def run(args: argparse.Namespace) -> int:
    from patchsort.draw.frame import ViewOptions
    from patchsort.draw.viewer import Viewer, ViewerError

    config = config_from_args(args)
    if not 0.5 <= args.scale <= 20:
        raise ConfigError(f"--scale: must be in 0.5..20 pixels per cm, got {args.scale:g}")
    if args.fps < 0:
        raise ConfigError(f"--fps: must be >= 0 (0: as fast as possible), got {args.fps:g}")
    options = ViewOptions(scale=args.scale, magnify=max(1, round(args.scale)))
    try:
        viewer = Viewer(config, options=options, fps=args.fps, screenshots=args.screenshots,
                        steps_per_frame=args.speed)
    except ViewerError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    print(KEYS)
    return viewer.run(args.max_frames)
