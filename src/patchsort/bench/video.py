"""What recording and watching cost (``patchsort bench --video``, needs the ``viz`` extra).

- Recording: ``patchsort run`` with and without ``--video``, in this process (kernels warm),
  the two alternating in each repetition so a busy machine slows both alike; their ratio,
  and what one composed frame costs, hence the rate if recording cost only composing.
  Recording should cost no more than the frames it draws.
- Watching: the live viewer at one step per frame, uncapped (its median and 95th percentile
  frame time, the share of frames within 1/30 s) and capped at 30 fps as a user sees it. The
  viewer should hold 30 frames per second.

Wall time here (an encoder and a window are other threads and processes). The viewer runs on
SDL's dummy driver unless ``SDL_VIDEODRIVER`` names another, so the figure is the same with
or without a display: composing and blitting, not the screen's refresh.
"""

from __future__ import annotations

import contextlib
import io
import os
import statistics
import tempfile
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

from patchsort.config import Config
from patchsort.draw.frame import ViewOptions, compose_frame
from patchsort.outputs import RunError
from patchsort.simulation import Simulation


@dataclass
class VideoPlan:
    """How much to measure."""

    controller: str = "seeker"
    robots: int = 3
    steps: int = 2000  # per run
    every: int = 10  # steps between recorded frames
    repeats: int = 5
    frames: int = 300  # viewer frames per figure

    @classmethod
    def quick(cls) -> VideoPlan:
        return cls(steps=60, repeats=3, frames=20)

    def config(self) -> Config:
        return Config.paper().with_overrides({"controller.name": self.controller,
                                              "robots.count": self.robots})


#: the command line's entry point, ``argv -> exit status`` (``patchsort.cli.main``)
Command = Callable[[list[str]], int]


def run_rate(plan: VideoPlan, command: Command, out: Path, video: Path | None,
             steps: int) -> float:
    """Steps per second of one ``patchsort run`` (recording to ``video`` if given).

    The command itself is what is timed (its recorder, its writes), not a rebuilt copy of it
    that could drift; the command line hands itself in, as bench/ sits below it.
    """
    argv = ["run", "--controller", plan.controller, "--robots", str(plan.robots),
            "--steps", str(steps), "--seed", "1", "--quiet", "--force", "--out", str(out)]
    if video is not None:
        argv += ["--video", str(video), "--every", str(plan.every)]
    t0 = time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()):
        if command(argv) != 0:  # its error line is on stderr already
            raise RunError(f"--video: patchsort {' '.join(argv)} failed")
    return steps / (time.perf_counter() - t0)


def compose_ms(plan: VideoPlan, n: int = 30) -> float:
    """Median milliseconds to compose one frame (no encoding), on fresh states."""
    sim = Simulation(plan.config(), seed=1)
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


def recording_lines(plan: VideoPlan, command: Command, progress: Callable[[str], None]
                    ) -> list[str]:
    """``run`` with and without ``--video``: medians of alternating repetitions."""
    plain, video = [], []
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        progress("recording (warm-up)")
        run_rate(plan, command, d / "w", d / "warm.mp4", min(50, plan.steps))
        for rep in range(plan.repeats):
            progress(f"recording, repetition {rep + 1}")
            plain.append(run_rate(plan, command, d / "a", None, plan.steps))
            video.append(run_rate(plan, command, d / "b", d / "v.mp4", plan.steps))
    progress("composing frames")
    frame_ms = compose_ms(plan)
    p, v = statistics.median(plain), statistics.median(video)
    frames = 1 + plan.steps // plan.every
    predicted = plan.steps / (plan.steps / p + frames * frame_ms / 1000)
    return ["| recording | median | min - max | unit |", "|---|---|---|---|",
            f"| `run`, no video | {p:,.0f} | {min(plain):,.0f} - {max(plain):,.0f} | steps/s |",
            f"| `run --video --every {plan.every}` | {v:,.0f} | {min(video):,.0f} - "
            f"{max(video):,.0f} | steps/s |",
            f"| compose one frame (no encoding) | {frame_ms:.1f} | | ms |", "",
            f"- with / without video: {v / p:.3f}; if recording cost only composing: "
            f"{predicted / p:.3f} ({predicted:,.0f} steps/s)"]


@contextlib.contextmanager
def _headless() -> Iterator[None]:
    """SDL's dummy video driver unless one is named (restored after)."""
    before = os.environ.get("SDL_VIDEODRIVER")
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    try:
        yield
    finally:
        if before is None:
            os.environ.pop("SDL_VIDEODRIVER", None)


def viewer_lines(plan: VideoPlan, progress: Callable[[str], None]) -> list[str]:
    """The viewer at one step per frame: uncapped, then capped at 30 fps."""
    from patchsort.draw.viewer import Viewer, ViewerError

    config = plan.config()
    with _headless():
        driver = os.environ["SDL_VIDEODRIVER"]
        try:
            progress("viewer, uncapped")
            viewer = Viewer(config, seed=1, fps=0)  # uncapped: how fast could it go?
        except ViewerError as err:
            return [f"- viewer: not measured ({err})"]
        try:
            for _ in range(10):
                viewer.frame()
            times = []
            for _ in range(plan.frames):
                t0 = time.perf_counter()
                viewer.frame()
                times.append(1000 * (time.perf_counter() - t0))
        finally:
            viewer.close()
        progress("viewer, capped at 30 fps")
        viewer = Viewer(config, seed=1, fps=30)  # as a user sees it
        try:
            for _ in range(10):
                viewer.frame()
            t0, s0 = time.perf_counter(), viewer.sim.steps_done
            for _ in range(plan.frames):
                viewer.frame()
            dt, steps = time.perf_counter() - t0, viewer.sim.steps_done - s0
        finally:
            viewer.close()
    ms = sorted(times)
    median = statistics.median(ms)
    within = sum(t <= 1000 / 30 for t in ms) / len(ms)
    return ["| viewer (1 step per frame) | figure | unit |", "|---|---|---|",
            f"| uncapped, median frame ({driver} driver) | {median:.1f} ({1000 / median:.0f} "
            "fps) | ms |",
            f"| uncapped, 95th percentile frame | {ms[int(0.95 * len(ms)) - 1]:.1f} | ms |",
            f"| uncapped, frames within 1/30 s | {100 * within:.0f} | % |",
            f"| capped at 30 fps: achieved | {plan.frames / dt:.1f} | fps |",
            f"| capped at 30 fps: simulation | {steps / dt:.1f} | steps/s |"]


def run_video_bench(plan: VideoPlan, command: Command,
                    progress: Callable[[str], None] = lambda s: None) -> list[str]:
    """Measure the plan, timing ``patchsort run`` through ``command``; the report's lines
    (two Markdown tables)."""
    return [*recording_lines(plan, command, progress), "", *viewer_lines(plan, progress)]
