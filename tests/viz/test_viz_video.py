"""Recording: ``patchsort run --video/--frames`` writes the frames it promises."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from patchsort import Config, Simulation
from patchsort.cli import main
from patchsort.draw.frame import ViewOptions, compose_frame
from patchsort.draw.video import GifWriter, PngFrames, Recorder, Threaded, open_video
from patchsort.outputs import OutputError

iio = pytest.importorskip("imageio.v3")
RUN = ["run", "--controller", "wander", "--robots", "3", "--seed", "2", "--quiet"]


def _expected_size(scale: float) -> tuple[int, int]:
    cfg = Config.paper().with_overrides({"controller.name": "wander", "robots.count": 3})
    rgb = compose_frame(Simulation(cfg, seed=2), 0,
                        ViewOptions(scale=scale, magnify=max(1, round(scale))))
    return rgb.shape[0], rgb.shape[1]


def test_sixty_frame_mp4_reads_back_with_sixty_frames_of_the_size(tmp_path: Path) -> None:
    video = tmp_path / "clip.mp4"
    args = [*RUN, "--steps", "118", "--every", "2", "--video", str(video),
            "--video-scale", "2", "--out", str(tmp_path / "r")]
    assert main(args) == 0
    frames = iio.imread(video)
    assert frames.shape == (60, *_expected_size(2.0), 3)
    assert sum(1 for _ in iio.imiter(video)) == 60
    # the run's own outputs are unchanged by recording
    assert (tmp_path / "r" / "metrics.csv").exists()
    assert (tmp_path / "r" / "final_state.json").exists()


def test_recording_leaves_the_trial_unchanged(tmp_path: Path) -> None:
    plain = [*RUN, "--steps", "40", "--out", str(tmp_path / "a")]
    recorded = [*RUN, "--steps", "40", "--out", str(tmp_path / "b"),
                "--frames", str(tmp_path / "png"), "--every", "20", "--video-scale", "1"]
    assert main(plain) == 0 and main(recorded) == 0
    for f in ("metrics.csv", "final_state.json", "config.toml"):
        assert (tmp_path / "a" / f).read_bytes() == (tmp_path / "b" / f).read_bytes()
    assert sorted(p.name for p in (tmp_path / "png").iterdir()) == [
        "frame_000000.png", "frame_000001.png", "frame_000002.png"]


def test_gif_and_png_frames_hold_every_frame(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    frames = [rng.integers(0, 255, (24, 32, 3), dtype=np.uint8) for _ in range(5)]
    gif, png = GifWriter(tmp_path / "a.gif", 10), PngFrames(tmp_path / "f")
    for f in frames:
        gif.append(f)
        png.append(f)
    gif.close()
    assert iio.imread(tmp_path / "a.gif").shape[:3] == (5, 24, 32)
    back = iio.imread(tmp_path / "f" / "frame_000003.png")
    assert np.array_equal(back, frames[3])  # PNG frames are lossless


def test_recorder_counts_the_initial_frame_and_one_per_every(tmp_path: Path) -> None:
    cfg = Config.paper().with_overrides({"controller.name": "wander"})
    sim = Simulation(cfg, seed=1)
    sink = PngFrames(tmp_path / "f")
    rec = Recorder([sink], every=5, options=ViewOptions(scale=1, magnify=1))
    rec.start(sim)
    sim.step(23)
    rec.close()
    assert rec.frames == 1 + 23 // 5 == sink.count


@pytest.mark.parametrize("argv, field", [
    (["--video", "x.avi2"], "--video"),
    (["--video", "x.mp4", "--fps", "0"], "--fps"),
    (["--video", "x.mp4", "--every", "0"], "--every"),
    (["--video", "x.mp4", "--video-robot", "3"], "--video-robot"),
])
def test_bad_recording_flags_are_one_line_errors_before_any_output(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], field: str) -> None:
    out = tmp_path / "r"
    assert main([*RUN, "--steps", "5", "--out", str(out), *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"error: {field}") and "\n" not in err
    assert not out.exists()


def test_open_video_refuses_a_folder_and_an_unwritable_place(tmp_path: Path) -> None:
    (tmp_path / "d.mp4").mkdir()
    with pytest.raises(OutputError, match="folder"):
        open_video(tmp_path / "d.mp4", 30)
    (tmp_path / "file").write_text("")
    with pytest.raises(OutputError, match="cannot write"):
        open_video(tmp_path / "file" / "x.mp4", 30)  # parent is a file


def test_threaded_writer_keeps_order_and_hands_errors_back() -> None:
    class Sink:
        def __init__(self) -> None:
            self.seen: list[int] = []
            self.closed = False

        def append(self, rgb: np.ndarray) -> None:
            if int(rgb[0, 0, 0]) == 99:
                raise OSError("disk full")
            self.seen.append(int(rgb[0, 0, 0]))

        def close(self) -> None:
            self.closed = True

    good = Sink()
    t = Threaded(good, depth=2)
    for i in range(10):
        t.append(np.full((2, 2, 3), i, dtype=np.uint8))
    t.close()
    assert good.seen == list(range(10)) and good.closed
    bad = Threaded(Sink())
    bad.append(np.full((2, 2, 3), 99, dtype=np.uint8))
    with pytest.raises(OSError, match="disk full"):
        bad.close()
