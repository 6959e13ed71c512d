"""What recording and watching cost: ``patchsort run`` with and without ``--video``, and
the live viewer's frame rate at one step per frame.

Recording should cost no more than the frames it draws; the viewer should hold 30 frames
per second at one step per frame. Run headless::

    SDL_VIDEODRIVER=dummy python benchmarks/bench_video.py --controller seeker

Prints medians of ``--repeats`` alternating repetitions (run without video, then with).
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import io
import os
import statistics
import tempfile
import time
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")


from patchsort.cli import main  # noqa: E402
from patchsort.config import Config  # noqa: E402
from patchsort.draw.frame import ViewOptions, compose_frame  # noqa: E402
from patchsort.simulation import Simulation  # noqa: E402


def time_run(controller: str, robots: int, steps: int, video: Path | None, every: int,
             out: Path) -> float:
    """Steps per second of one ``patchsort run`` (in this process, camera kernels warm)."""
    argv = ["run", "--controller", controller, "--robots", str(robots), "--steps", str(steps),
            "--seed", "1", "--quiet", "--force", "--out", str(out)]
    if video is not None:
        argv += ["--video", str(video), "--every", str(every)]
    t0 = time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(argv) == 0
    return steps / (time.perf_counter() - t0)


def bench_recording(args: argparse.Namespace) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        time_run(args.controller, args.robots, 50, d / "warm.mp4", args.every, d / "w")
        plain, video = [], []
        for _ in range(args.repeats):
            plain.append(time_run(args.controller, args.robots, args.steps, None,
                                  args.every, d / "a"))
            video.append(time_run(args.controller, args.robots, args.steps, d / "v.mp4",
                                  args.every, d / "b"))
        frame_ms = _frame_cost_ms(args)
    p, v = statistics.median(plain), statistics.median(video)
    frames = 1 + args.steps // args.every
    predicted = args.steps / (args.steps / p + frames * frame_ms / 1000)
    print(f"run {args.controller}, {args.robots} robots, {args.steps} steps, "
          f"median of {args.repeats}:")
    print(f"  no video            {p:8.0f} steps/s")
    print(f"  --video --every {args.every:<3} {v:8.0f} steps/s   ratio {v / p:.3f}")
    print(f"  compose one frame   {frame_ms:8.1f} ms (without encoding); if recording cost only "
          f"composing, {predicted:.0f} steps/s")


def _frame_cost_ms(args: argparse.Namespace, n: int = 30) -> float:
    cfg = Config.paper().with_overrides({"controller.name": args.controller,
                                         "robots.count": args.robots})
    sim = Simulation(cfg, seed=1)
    sim.step(5)
    compose_frame(sim)
    times = []
    for _ in range(n):
        sim.step(1)
        if any(c.needs_percept for c in sim.controllers):
            sim.percepts()  # the next step reuses this render: it is the step's, not the frame's
        t0 = time.perf_counter()
        compose_frame(sim, 0, ViewOptions())
        times.append(time.perf_counter() - t0)
    return 1000 * statistics.median(times)


def bench_viewer(args: argparse.Namespace) -> None:
    from patchsort.draw.viewer import Viewer

    cfg = Config.paper().with_overrides({"controller.name": args.controller,
                                         "robots.count": args.robots})
    v = Viewer(cfg, seed=1, fps=0)  # uncapped: how fast could it go?
    for _ in range(10):
        v.frame()
    times = []
    for _ in range(args.frames):
        t0 = time.perf_counter()
        v.frame()
        times.append(time.perf_counter() - t0)
    v.close()
    ms = sorted(1000 * t for t in times)
    under = sum(t <= 1000 / 30 for t in ms) / len(ms)
    print(f"viewer {args.controller}, {args.robots} robots, 1 step/frame, uncapped, "
          f"{args.frames} frames ({os.environ.get('SDL_VIDEODRIVER', 'display')} driver):")
    print(f"  median {statistics.median(ms):.1f} ms/frame = {1000 / statistics.median(ms):.0f} fps,"
          f" 95th percentile {ms[int(0.95 * len(ms)) - 1]:.1f} ms;"
          f" {100 * under:.0f} % of frames within 33.3 ms")
    v = Viewer(cfg, seed=1, fps=30)  # as a user sees it: clock capped at 30 fps
    for _ in range(10):
        v.frame()
    t0, s0 = time.perf_counter(), v.sim.steps_done
    for _ in range(args.frames):
        v.frame()
    dt = time.perf_counter() - t0
    steps = v.sim.steps_done - s0
    v.close()
    print(f"  capped at 30 fps: {args.frames / dt:.1f} fps achieved, {steps / dt:.1f} steps/s")


@functools.cache
def main_() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--controller", default="seeker")
    ap.add_argument("--robots", type=int, default=3)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--every", type=int, default=10)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--frames", type=int, default=300)
    args = ap.parse_args()
    bench_recording(args)
    bench_viewer(args)


if __name__ == "__main__":
    main_()
