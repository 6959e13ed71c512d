"""``patchsort run``: one seeded trial, its metrics log and final state written to a folder.

The files are written only once the trial has run and all three are made, so a run that
fails or is interrupted leaves no partial folder (a folder it created is removed).
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path
from typing import TYPE_CHECKING

from tqdm import tqdm

from patchsort.commands.common import add_config_flags, config_from_args
from patchsort.metrics import sorting_metrics
from patchsort.outputs import OutputError, atomic_write, csv_text, json_text, prepare_out_dir
from patchsort.simulation import Simulation

if TYPE_CHECKING:  # the recording modules are imported only when recording
    from patchsort.draw.video import FrameSink, Recorder

HELP = "run one seeded trial and write config.toml, metrics.csv and final_state.json"


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_config_flags(p)
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created)")
    p.add_argument("--force", action="store_true", help="write into a non-empty folder")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_video_arguments(p)


def add_video_arguments(p: argparse.ArgumentParser) -> None:
    """Headless recording of the viewer's picture (table, camera panel, status line)."""
    g = p.add_argument_group("recording (needs the viz extra for mp4)")
    g.add_argument("--video", metavar="FILE", help="record the view to FILE (.mp4 or .gif)")
    g.add_argument("--frames", metavar="DIR", help="write the view as numbered PNG frames")
    g.add_argument("--fps", type=float, default=30.0, help="video frame rate (default 30)")
    g.add_argument("--every", type=int, default=10, metavar="N",
                   help="one frame every N steps, plus the initial state (default 10)")
    g.add_argument("--video-scale", type=float, default=4.0, metavar="PX",
                   help="table pixels per cm in the recording (default 4)")
    g.add_argument("--video-robot", type=int, default=0, metavar="I",
                   help="robot whose camera panel is shown (default 0)")


def run(args: argparse.Namespace) -> int:
    config = config_from_args(args)
    out = Path(args.out)
    sim = Simulation(config)  # validates everything (controller name included) first
    recorder = make_recorder(args, sim)
    created = not out.exists()
    try:
        prepare_out_dir(out, args.force)
        try:
            if recorder is not None:
                recorder.start(sim)
            _advance(sim, config.experiment.steps, args.quiet,
                     "run" if recorder is None else "record")
        finally:
            if recorder is not None:
                recorder.close()
        files = {"config.toml": config.to_toml(),
                 "metrics.csv": csv_text(sim.metrics_columns(), sim.log),
                 "final_state.json": json_text(sim.final_state())}
        for name, text in files.items():  # all made before any is written
            atomic_write(out / name, text)
    except BaseException:
        if created:  # a failed or interrupted run leaves no folder of its own behind
            shutil.rmtree(out, ignore_errors=True)
        raise
    st = sim.state()
    m = sorting_metrics(st.puck_xy, st.puck_colour, config)
    print(f"step {st.step}: completion {m.completion:.1f} %, {m.n_clusters} clusters -> {out}")
    if recorder is not None:
        where = " and ".join(str(w) for w in (args.video, args.frames) if w)
        print(f"recorded {recorder.frames} frames -> {where}")
    return 0


def _advance(sim: Simulation, steps: int, quiet: bool, desc: str) -> None:
    chunk = max(1, min(1000, steps // 100 or 1))
    with tqdm(total=steps, unit="step", disable=quiet or None, desc=desc) as bar:
        done = 0
        while done < steps:
            n = min(chunk, steps - done)
            sim.step(n)
            done += n
            bar.update(n)


def make_recorder(args: argparse.Namespace, sim: Simulation) -> Recorder | None:
    """A recorder for ``--video``/``--frames`` (None without either), flags checked before
    anything is written; ``start`` it to record."""
    if not (getattr(args, "video", None) or getattr(args, "frames", None)):
        return None
    from patchsort.draw.frame import ViewOptions
    from patchsort.draw.video import PngFrames, Recorder, Threaded, open_video

    if args.every < 1:
        raise OutputError(f"--every: must be >= 1, got {args.every}")
    if not 0 <= args.video_robot < sim.config.robots.count:
        raise OutputError(f"--video-robot: must be in 0..{sim.config.robots.count - 1}, "
                          f"got {args.video_robot}")
    if not 0.5 <= args.video_scale <= 20:
        raise OutputError(f"--video-scale: must be in 0.5..20 pixels per cm, "
                          f"got {args.video_scale:g}")
    sinks: list[FrameSink] = []
    if args.video:
        sinks.append(open_video(args.video, args.fps))
    if args.frames:
        sinks.append(Threaded(PngFrames(Path(args.frames), args.force)))
    magnify = max(1, round(args.video_scale))
    return Recorder(sinks, args.every, args.video_robot,
                    ViewOptions(scale=args.video_scale, magnify=magnify))
