"""Camera sources: RGB frames (H, W, 3) uint8, one per control step, from a folder, a video
file or an OpenCV capture.

``open_source(spec)`` reads ``patchsort drive --camera SRC``:

- a folder: its PNG and JPEG files in name order (Pillow), so ``frame_00001.png`` ... replay
  as the robot saw them; a folder of lossless PNGs of our renders gives back their labels;
- a video file (.mkv, .mp4, .avi, .mov, .webm) through imageio-ffmpeg (the viz extra), read
  as rgb24; only a lossless one (``record.write_video``: FFV1 in .mkv) keeps the colours
  exactly, a lossy codec blurs the edges of blobs;
- ``cam:N`` (camera N) or a URL (``http://``, ``rtsp://``, ...: the SRV-1 and most robot
  cameras stream MJPEG over HTTP) through ``cv2.VideoCapture``: OpenCV is the optional extra
  ``robot`` and imported only here; without it the source is one line, exit 2.

A source is iterated once; ``close`` releases the file or device (the loop calls it).
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from types import ModuleType
from typing import Any, Protocol

import numpy as np

from patchsort.config import ConfigError

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg")
VIDEO_SUFFIXES = (".mkv", ".mp4", ".avi", ".mov", ".webm")
URL_SCHEMES = ("http://", "https://", "rtsp://", "rtmp://", "udp://", "tcp://")


class FrameSource(Protocol):
    """Frames of one camera: iterate for RGB uint8 arrays (H, W, 3); ``name`` for messages."""

    name: str

    def __iter__(self) -> Iterator[np.ndarray]: ...

    def close(self) -> None: ...


class FolderSource:
    """The pictures of a folder (PNG, JPEG) in name order."""

    def __init__(self, folder: Path) -> None:
        self.name = str(folder)
        self.files = sorted(p for p in folder.iterdir()
                            if p.is_file() and p.suffix.lower() in IMAGE_SUFFIXES)
        if not self.files:
            raise ConfigError(f"--camera: {folder} holds no picture "
                              f"({', '.join(IMAGE_SUFFIXES)})")

    def __iter__(self) -> Iterator[np.ndarray]:
        from PIL import Image, UnidentifiedImageError

        for path in self.files:
            try:
                with Image.open(path) as im:
                    yield np.asarray(im.convert("RGB"))
            except (UnidentifiedImageError, OSError, ValueError) as err:
                raise ConfigError(f"--camera: {path}: not a picture "
                                  f"({type(err).__name__})") from None

    def close(self) -> None:
        """Nothing to release."""


class VideoSource:
    """The frames of a video file, decoded by imageio-ffmpeg's ffmpeg as rgb24."""

    def __init__(self, path: Path) -> None:
        try:
            import imageio_ffmpeg
        except ModuleNotFoundError:
            raise ConfigError("--camera: a video needs imageio-ffmpeg: "
                              "pip install 'patchsort[viz]'") from None
        self.name = str(path)
        self._reader: Any = imageio_ffmpeg.read_frames(str(path), pix_fmt="rgb24")
        try:
            meta = next(self._reader)
        except (OSError, RuntimeError, StopIteration) as err:
            raise ConfigError(f"--camera: {path}: not a video ffmpeg can read "
                              f"({type(err).__name__})") from None
        self.width, self.height = (int(v) for v in meta["size"])

    def __iter__(self) -> Iterator[np.ndarray]:
        for raw in self._reader:
            yield np.frombuffer(raw, dtype=np.uint8).reshape(self.height, self.width, 3)

    def close(self) -> None:
        self._reader.close()  # ends the ffmpeg process


def import_opencv() -> ModuleType:
    """``cv2``, or one line saying how to install it (OpenCV is optional: the robot extra)."""
    try:
        import cv2
    except ModuleNotFoundError:
        raise ConfigError("--camera: cam:N and stream URLs need OpenCV: "
                          "pip install 'patchsort[robot]'") from None
    return cv2


class CaptureSource:
    """An OpenCV capture: camera ``N`` (``cam:N``) or a stream URL; frames turned BGR -> RGB.
    It ends when the capture gives no frame (a stream that closes, a camera unplugged)."""

    def __init__(self, target: int | str) -> None:
        self._cv2 = import_opencv()
        self.name = f"cam:{target}" if isinstance(target, int) else target
        self._cap = self._cv2.VideoCapture(target)
        if not self._cap.isOpened():
            raise ConfigError(f"--camera: {self.name}: OpenCV cannot open it")

    def __iter__(self) -> Iterator[np.ndarray]:
        while True:
            ok, bgr = self._cap.read()
            if not ok:
                return
            yield np.ascontiguousarray(self._cv2.cvtColor(bgr, self._cv2.COLOR_BGR2RGB))

    def close(self) -> None:
        self._cap.release()


def open_source(spec: str) -> FrameSource:
    """The source ``--camera SRC`` names (module docstring); a bad one is one line."""
    if spec.startswith("cam:"):
        index = spec.removeprefix("cam:")
        if not index.isdigit():
            raise ConfigError(f"--camera: {spec}: cam:N takes a camera number N >= 0")
        return CaptureSource(int(index))
    if spec.lower().startswith(URL_SCHEMES):
        return CaptureSource(spec)
    path = Path(spec)
    if path.is_dir():
        return FolderSource(path)
    if path.is_file() and path.suffix.lower() in VIDEO_SUFFIXES:
        return VideoSource(path)
    if not path.exists():
        raise ConfigError(f"--camera: {spec}: no such folder or file (or give cam:N or a URL)")
    raise ConfigError(f"--camera: {spec}: neither a folder of pictures nor a video "
                      f"({', '.join(VIDEO_SUFFIXES)})")
