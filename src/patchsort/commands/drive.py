"""``patchsort drive``: the robot loop off the simulator (issue 22, part 5).

Frames from ``--camera`` (a folder of pictures, a video file, ``cam:N`` or a stream URL:
``robot.sources``) are segmented into our label image, measured by the trial's sensor and
handed to a controller of the registry (``--controller``, any name ``run`` takes, incl.
``evolved:PATH`` and ``sb3:PATH``), which is stepped as the simulation steps robot
``--robot`` of a trial of ``--seed`` (``robot.loop``). Its commands go to ``--driver``:
``log`` (one CSV line per frame, to ``--out`` or stdout; JSON lines for a ``.jsonl``
file), ``tcp:HOST:PORT`` or ``serial:DEV`` (the ``M <left> <right>`` line protocol of
``robot.drivers``; with ``--out`` logged too). Progress (frames/s) goes to stderr.

Colours are read with the config's ``[camera.colour_model]``, else in our renders' colour
view (as ``perceive``); ``--calibration`` and the gripper masks as for ``perceive``.

Every flag is checked before the camera or the robot link is opened and before anything
is written: one line naming it, exit status 2. Ctrl-C stops between frames, closes the
camera and the driver (a robot link is sent its stop command first) and exits 130.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from patchsort.commands.perceive import camera_and_colours, camera_config
from patchsort.config import Config, ConfigError
from patchsort.outputs import OutputError

HELP = ("drive a robot (or a log) from camera frames with any controller: the simulation's "
        "perception and controllers off the simulator")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--camera", required=True, metavar="SRC",
                   help="a folder of pictures, a video file, cam:N (OpenCV) or a stream URL")
    p.add_argument("--controller", default="seeker", metavar="NAME",
                   help="controller (default seeker; evolved:PATH, sb3:PATH too)")
    p.add_argument("--driver", default="log", metavar="log|tcp:HOST:PORT|serial:DEV",
                   help="where commands go (default log)")
    p.add_argument("--out", metavar="FILE", help="the log (CSV; JSON lines for .jsonl); "
                   "default: stdout for --driver log, none for a robot link")
    p.add_argument("--force", action="store_true", help="overwrite --out")
    p.add_argument("--config", metavar="FILE", help="TOML config: camera, "
                   "[camera.colour_model], robots' speeds, controller parameters")
    p.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                   help="override any config field (repeatable)")
    p.add_argument("--seed", type=int, default=0,
                   help="the trial seed the controller's generator comes from (default 0)")
    p.add_argument("--robot", type=int, default=0, metavar="I",
                   help="drive as robot I of that trial (its generator; default 0)")
    p.add_argument("--max-frames", type=int, metavar="N", help="stop after N frames")
    p.add_argument("--period", type=float, default=0.0, metavar="S",
                   help="at least S seconds per step (default 0: as fast as frames come; "
                   "the simulation's step is physics.dt * physics.substeps = 0.214 s)")
    p.add_argument("--wheel-base", type=float, metavar="CM",
                   help="wheel (track) separation for the wheel speeds (default robots.width)")
    p.add_argument("--baud", type=int, default=115200, help="serial:DEV's baud rate")
    p.add_argument("--calibration", metavar="FILE",
                   help="an OCamCalib calib_results.txt of your camera (sets camera.model)")
    p.add_argument("--body-mask", metavar="PNG", help="mask of the own gripper body")
    p.add_argument("--hole-mask", metavar="PNG", help="mask of the gripper hole")


def _check_flags(args: argparse.Namespace, config: Config) -> Path | None:
    """The numeric flags and ``--out``; the log path (None: stdout or no log)."""
    from patchsort.robot.drivers import parse_driver_spec

    if not 0 <= args.robot < config.robots.count:
        raise ConfigError(f"--robot: must be 0..{config.robots.count - 1} (robots.count "
                          f"{config.robots.count}; got {args.robot})")
    if args.max_frames is not None and args.max_frames < 1:
        raise ConfigError(f"--max-frames: must be >= 1 (got {args.max_frames})")
    if not 0 <= args.period <= 60:
        raise ConfigError(f"--period: must be 0..60 seconds (got {args.period})")
    if args.wheel_base is not None and not 0 < args.wheel_base <= 1000:
        raise ConfigError(f"--wheel-base: must be in (0, 1000] cm (got {args.wheel_base})")
    if args.baud <= 0:
        raise ConfigError(f"--baud: must be > 0 (got {args.baud})")
    parse_driver_spec(args.driver)
    if args.out is None:
        return None
    out = Path(args.out)
    if out.is_dir():
        raise OutputError(f"--out: {out} is a folder; give a file")
    if out.exists() and not args.force:
        raise OutputError(f"--out: {out} exists; pass --force to overwrite it")
    if not out.parent.is_dir():
        raise OutputError(f"--out: {out.parent} is not a folder")
    return out


class _Progress:
    """A line on stderr every ``every`` seconds: frames done and frames per second."""

    def __init__(self, every: float = 2.0) -> None:
        self.every, self._next = every, every

    def __call__(self, frames: int, seconds: float) -> None:
        if seconds >= self._next:
            self._next = seconds + self.every
            print(f"drive: {frames} frames, {frames / seconds:.1f} frames/s",
                  file=sys.stderr, flush=True)


def run(args: argparse.Namespace) -> int:
    from patchsort.robot.drivers import DifferentialDrive, open_driver
    from patchsort.robot.loop import drive, perception_for, robot_controller
    from patchsort.robot.sources import open_source

    config = camera_config(args)
    log = _check_flags(args, config)
    cal, model = camera_and_colours(args, config)
    controller = robot_controller(config, args.robot)
    perception = perception_for(config, controller, model, cal)
    wheels = DifferentialDrive.from_config(config, args.wheel_base)
    source = open_source(args.camera)
    try:
        driver = open_driver(args.driver, wheels, log, args.baud)
    except BaseException:
        source.close()
        raise
    t0 = time.perf_counter()
    result = drive(source, controller, driver, perception, max_frames=args.max_frames,
                   period=args.period, progress=_Progress())
    n = len(result.steps)
    rate = n / result.seconds if result.seconds > 0 else 0.0
    blind = sum(not s.sensed for s in result.steps)
    where = f"; log -> {log}" if log is not None else ""
    print(f"drive: {n} frames from {source.name} in {time.perf_counter() - t0:.1f} s "
          f"({rate:.1f} frames/s; {blind} blind steps), {config.controller.name} -> "
          f"{args.driver}{where}", file=sys.stderr)
    if result.interrupted:
        print("drive: interrupted; camera and driver closed", file=sys.stderr)
        return 130
    return 0
