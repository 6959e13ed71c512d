"""A robot's view filmed in a simulated trial, to check the loop against the simulation.

``record_view`` steps a trial rendering every robot every step (as ``skip_blind_frames =
False`` does: the trial is the same bit for bit) and keeps robot I's frame in our colour
view (``draw.palette.label_palette``: what ``patchsort perceive`` reads back exactly) and
the command its controller gave on it. ``write_folder`` saves the frames as numbered PNGs,
``write_video`` as a lossless video (FFV1 in Matroska, RGB as bgr0: it decodes to the same
bytes, tested), both readable by ``sources.open_source``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from patchsort.config import Config
from patchsort.draw.palette import colour_view, label_palette
from patchsort.outputs import OutputError
from patchsort.simulation import Simulation


@dataclass(frozen=True, slots=True)
class Recording:
    """Per step: robot I's frame (H, W, 3) uint8, its command and behaviour after it."""

    robot: int
    frames: list[np.ndarray]
    commands: list[tuple[float, float]]
    behaviours: list[str]


def record_view(config: Config, seed: int, steps: int, robot: int = 0) -> Recording:
    """``steps`` control steps of a trial of ``config`` and ``seed``, robot ``robot`` filmed."""
    sim = Simulation(config, seed=seed)
    if not 0 <= robot < len(sim.controllers):
        raise ValueError(f"robot {robot}: the trial has robots 0..{len(sim.controllers) - 1}")
    palette = label_palette(config.pucks.colours)
    frames: list[np.ndarray] = []
    commands: list[tuple[float, float]] = []
    behaviours: list[str] = []
    for _ in range(steps):
        sensed = sim.sense(None, labels=True)  # every robot: the frame exists every step
        assert sensed.labels is not None
        frames.append(colour_view(sensed.labels[robot], palette))
        cmds = sim.decide(sensed)
        commands.append((float(cmds[robot][0]), float(cmds[robot][1])))
        behaviours.append(sim.controllers[robot].behaviour)
        sim.advance(cmds)
    return Recording(robot, frames, commands, behaviours)


def write_folder(frames: Sequence[np.ndarray], folder: Path, force: bool = False) -> None:
    """``folder/frame_00000.png``, ... (created; existing frames only with ``force``)."""
    from PIL import Image

    folder.mkdir(parents=True, exist_ok=True)
    names = [folder / f"frame_{k:05d}.png" for k in range(len(frames))]
    taken = [p for p in names if p.exists()]
    if taken and not force:
        raise OutputError(f"--out: {taken[0]} exists; pass --force to overwrite it")
    for path, rgb in zip(names, frames, strict=True):
        Image.fromarray(rgb).save(path)


def write_video(frames: Sequence[np.ndarray], path: Path, fps: float = 14 / 3,
                force: bool = False) -> None:
    """A lossless FFV1 .mkv of the frames (default: the simulation's 14/3 steps per second)."""
    import imageio_ffmpeg

    if path.suffix != ".mkv":
        raise OutputError(f"--video: {path}: a lossless video is written as .mkv")
    if path.exists() and not force:
        raise OutputError(f"--video: {path} exists; pass --force to overwrite it")
    h, w = frames[0].shape[:2]
    writer = imageio_ffmpeg.write_frames(
        str(path), (w, h), fps=fps, codec="ffv1", pix_fmt_in="rgb24", pix_fmt_out="bgr0",
        macro_block_size=1, quality=None, ffmpeg_log_level="error")
    writer.send(None)  # start ffmpeg
    for rgb in frames:
        writer.send(np.ascontiguousarray(rgb))
    writer.close()
