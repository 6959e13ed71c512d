"""Writing frames of a running simulation to files: mp4, GIF or numbered PNG frames.

The frames are ``draw.frame.render_frame``'s, the view the live window shows. The writers
(mp4 through imageio-ffmpeg, GIF through Pillow, PNG frames) take one RGB array at a time;
``Recorder`` is the simulation observer that feeds them every ``every`` steps. Nothing in
the simulation core imports this module.
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from PIL import Image

from patchsort.draw.frame import LastSight, ViewOptions, compose_frame
from patchsort.outputs import OutputError, prepare_out_dir
from patchsort.simulation import Simulation

VIDEO_SUFFIXES = (".mp4", ".mkv", ".mov", ".avi", ".webm")


# ---- writers ------------------------------------------------------------------
class FrameSink(Protocol):
    """Somewhere frames go, one RGB array at a time."""

    def append(self, rgb: np.ndarray) -> None: ...

    def close(self) -> None: ...


class FfmpegWriter:
    """An mp4 (or other ffmpeg container) written frame by frame through imageio-ffmpeg."""

    def __init__(self, path: Path, fps: float) -> None:
        try:
            import imageio_ffmpeg
        except ModuleNotFoundError:
            raise OutputError("--video: mp4 needs imageio-ffmpeg: "
                              "pip install 'patchsort[viz]'") from None
        self._ffmpeg = imageio_ffmpeg
        self.path, self.fps = path, fps
        self._gen: Any = None
        self._size: tuple[int, int] | None = None

    def append(self, rgb: np.ndarray) -> None:
        h, w = rgb.shape[:2]
        if self._gen is None:
            self._size = (w, h)
            # macro_block_size=2: keep the frame size (yuv420p needs even sides only).
            # ultrafast at x264's default crf 23: 5 ms of CPU a frame instead of 11 for
            # veryfast (measured at 1392 x 506), the same fidelity, files twice as large
            self._gen = self._ffmpeg.write_frames(
                str(self.path), (w, h), fps=self.fps, codec="libx264", quality=None,
                macro_block_size=2, ffmpeg_log_level="error",
                output_params=["-preset", "ultrafast", "-crf", "23"])
            self._gen.send(None)
        if (w, h) != self._size:
            raise OutputError(f"--video: frame size changed from {self._size} to {(w, h)}")
        try:
            self._gen.send(np.ascontiguousarray(rgb[:, :, :3]))
        except (OSError, RuntimeError) as err:  # ffmpeg died: disk full, bad path, ...
            self._gen = None
            raise OutputError(f"--video: writing {self.path} failed: {_first_line(err)}"
                              ) from None

    def close(self) -> None:
        if self._gen is not None:
            gen, self._gen = self._gen, None
            try:
                gen.close()
            except (OSError, RuntimeError) as err:
                raise OutputError(f"--video: finishing {self.path} failed: {_first_line(err)}"
                                  ) from None


def _first_line(err: BaseException) -> str:
    return (str(err).strip().splitlines() or [type(err).__name__])[0]


class GifWriter:
    """An animated GIF. Pillow writes a GIF at once, so frames wait in memory (palette
    images, one byte a pixel): meant for short clips; use mp4 for long recordings."""

    def __init__(self, path: Path, fps: float) -> None:
        self.path, self.fps = path, fps
        self._frames: list[Image.Image] = []

    def append(self, rgb: np.ndarray) -> None:
        img = Image.fromarray(np.ascontiguousarray(rgb[:, :, :3]))
        self._frames.append(img.quantize(colors=256, method=Image.Quantize.FASTOCTREE))

    def close(self) -> None:
        if not self._frames:
            return
        first, *rest = self._frames
        first.save(self.path, save_all=True, append_images=rest, loop=0,
                   duration=max(20, int(round(1000 / self.fps))), optimize=False)
        self._frames = []


class PngFrames:
    """Numbered PNG files ``frame_000000.png``, ... in a folder."""

    def __init__(self, folder: Path, force: bool = False) -> None:
        prepare_out_dir(folder, force, flag="--frames")
        self.folder = folder
        self.count = 0

    def append(self, rgb: np.ndarray) -> None:
        Image.fromarray(np.ascontiguousarray(rgb[:, :, :3])).save(
            self.folder / f"frame_{self.count:06d}.png", compress_level=1)
        self.count += 1

    def close(self) -> None:
        pass


class Threaded:
    """Feeds a sink from a background thread, so encoding and writing (which release the
    GIL) overlap the simulation. At most ``depth`` frames wait; errors surface on the next
    ``append`` or on ``close``."""

    def __init__(self, sink: FrameSink, depth: int = 4) -> None:
        self.sink = sink
        self._queue: queue.Queue[np.ndarray | None] = queue.Queue(maxsize=depth)
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._work, name="frame-writer", daemon=True)
        self._thread.start()

    def _work(self) -> None:
        while (rgb := self._queue.get()) is not None:
            if self._error is None:
                try:
                    self.sink.append(rgb)
                except BaseException as err:  # handed to the caller's thread
                    self._error = err

    def _raise(self) -> None:
        if self._error is not None:
            err, self._error = self._error, None
            raise err

    def append(self, rgb: np.ndarray) -> None:
        self._raise()
        self._queue.put(rgb)

    def close(self) -> None:
        if self._thread.is_alive():
            self._queue.put(None)
            self._thread.join()
        self.sink.close()
        self._raise()


def open_video(path: str | Path, fps: float = 30.0) -> FrameSink:
    """A writer chosen by the file's suffix: ``.gif`` or an ffmpeg container (``.mp4``)."""
    p = Path(path)
    suffix = p.suffix.lower()
    if fps <= 0:
        raise OutputError(f"--fps: must be > 0, got {fps:g}")
    if suffix != ".gif" and suffix not in VIDEO_SUFFIXES:
        raise OutputError(f"--video: {p.name}: use a .mp4 or .gif file name "
                          f"(also {', '.join(VIDEO_SUFFIXES[1:])})")
    if p.is_dir():
        raise OutputError(f"--video: {p} is a folder; give a file name such as out.mp4")
    try:  # fail now, in one line, rather than from inside ffmpeg after the first frame
        p.parent.mkdir(parents=True, exist_ok=True)
        existed = p.exists()
        p.open("ab").close()  # writable? (leaves an existing file as it is)
        if not existed:
            p.unlink()
    except OSError as err:
        raise OutputError(f"--video: cannot write {p}: {err.strerror or err}") from None
    return GifWriter(p, fps) if suffix == ".gif" else Threaded(FfmpegWriter(p, fps))


# ---- recording a running simulation ---------------------------------------------
class Recorder:
    """An observer that sends a frame to its sinks every ``every`` steps.

    Call ``start`` for the frame of the current state (step 0 for a new trial); after
    ``n`` more steps a recording holds ``1 + n // every`` frames.
    """

    def __init__(self, sinks: Sequence[FrameSink], every: int = 10, selected: int = 0,
                 options: ViewOptions | None = None) -> None:
        if every < 1:
            raise OutputError(f"--every: must be >= 1, got {every}")
        self.sinks = list(sinks)
        self.every = every
        self.selected = selected
        self.options = options or ViewOptions()
        self.sight = LastSight(every)
        self.frames = 0

    def start(self, sim: Simulation) -> None:
        """Record the current state and watch ``sim`` from now on."""
        self._record(sim)
        self.sight.attach(sim)
        sim.observers.append(self)

    def __call__(self, sim: Simulation) -> None:
        if sim.steps_done % self.every == 0:
            self._record(sim)

    def _record(self, sim: Simulation) -> None:
        rgb = compose_frame(sim, self.selected, self.options, sight=self.sight)
        for sink in self.sinks:
            sink.append(rgb)
        self.frames += 1

    def close(self) -> None:
        for sink in self.sinks:
            sink.close()
