"""``patchsort drive`` and ``patchsort.robot``: a trial's own frames, driven off the
simulator, give the commands the simulation gave (issue 22, part 5)."""

from __future__ import annotations

import csv
import json
import os
import re
import socket
import subprocess
import sys
import threading
import types
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from patchsort import Config
from patchsort.camera.cache import camera_for
from patchsort.cli import main
from patchsort.draw.palette import palette_colour_model
from patchsort.robot.drivers import DifferentialDrive, LogDriver, TextProtocolDriver, tcp_link
from patchsort.robot.loop import drive, perception_for, robot_controller
from patchsort.robot.record import Recording, record_view, write_folder, write_video
from patchsort.robot.sources import VideoSource, open_source

SEED, STEPS = 4, 120
SETS = ["--set", "robots.count=3"]  # the trial filmed (the paper's count, said outright)


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> tuple[Recording, Path, Path]:
    """Robot 0 of a 3-robot SEEKER trial filmed for 120 steps: the recording, its frames as
    a PNG folder and as a lossless video."""
    config = Config.paper().with_overrides({"robots.count": 3})
    rec = record_view(config, SEED, STEPS, robot=0)
    where = tmp_path_factory.mktemp("view")
    write_folder(rec.frames, where / "frames")
    write_video(rec.frames, where / "view.mkv")
    return rec, where / "frames", where / "view.mkv"


def read_log(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def test_the_recording_has_blind_steps_and_several_behaviours(
        recorded: tuple[Recording, Path, Path]) -> None:
    """The check below is worth something only if the controller replays blind cycles
    (act(None)) and switches behaviours within the recording."""
    rec, folder, _ = recorded
    assert len(rec.frames) == len(rec.commands) == STEPS
    assert len(list(folder.glob("*.png"))) == STEPS
    assert {"colour_back_up", "colour_seek", "straight"} <= set(rec.behaviours)


def test_the_lossless_video_gives_the_frames_back_bit_for_bit(
        recorded: tuple[Recording, Path, Path]) -> None:
    rec, _, video = recorded
    source = VideoSource(video)
    try:
        back = list(source)
    finally:
        source.close()
    assert len(back) == STEPS
    assert all(np.array_equal(a, b) for a, b in zip(back, rec.frames, strict=True))


@pytest.mark.parametrize("which", ["folder", "video"])
def test_driving_the_trials_frames_gives_the_trials_commands(
        recorded: tuple[Recording, Path, Path], which: str, tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    rec, folder, video = recorded
    log = tmp_path / "drive.csv"
    camera = folder if which == "folder" else video
    assert main(["drive", "--camera", str(camera), "--seed", str(SEED), "--out", str(log),
                 *SETS]) == 0
    rows = read_log(log)
    assert [(float(r["forward"]), float(r["turn"])) for r in rows] == rec.commands
    assert [r["behaviour"] for r in rows] == rec.behaviours
    assert [int(r["frame"]) for r in rows] == list(range(STEPS))
    err = capsys.readouterr().err
    assert f"drive: {STEPS} frames from {camera}" in err
    blind = re.search(r"; (\d+) blind steps", err)
    assert blind and 0 < int(blind.group(1)) < STEPS  # act(None) was exercised too


def test_another_seed_gives_other_commands(recorded: tuple[Recording, Path, Path],
                                           tmp_path: Path) -> None:
    """The equality above is the seed's generator at work, not commands that ignore it."""
    rec, folder, _ = recorded
    log = tmp_path / "other.csv"
    assert main(["drive", "--camera", str(folder), "--seed", str(SEED + 1), "--out",
                 str(log), *SETS]) == 0
    assert [(float(r["forward"]), float(r["turn"])) for r in read_log(log)] != rec.commands


def test_the_robot_count_does_not_change_a_robots_controller(
        recorded: tuple[Recording, Path, Path], tmp_path: Path) -> None:
    """Robot I's generator is the seed's I-th stream whatever the trial's robot count."""
    rec, folder, _ = recorded
    log = tmp_path / "six.csv"
    assert main(["drive", "--camera", str(folder), "--seed", str(SEED), "--out",
                 str(log), "--set", "robots.count=6"]) == 0
    assert [(float(r["forward"]), float(r["turn"])) for r in read_log(log)] == rec.commands


def test_robot_one_drives_as_robot_one(tmp_path: Path) -> None:
    config = Config.paper().with_overrides({"robots.count": 3})
    rec = record_view(config, SEED, 60, robot=1)
    write_folder(rec.frames, tmp_path / "frames")
    log = tmp_path / "one.csv"
    assert main(["drive", "--camera", str(tmp_path / "frames"), "--seed", str(SEED),
                 "--robot", "1", "--out", str(log), *SETS]) == 0
    assert [(float(r["forward"]), float(r["turn"])) for r in read_log(log)] == rec.commands


def _fake_cv2(frames: list[np.ndarray]) -> types.ModuleType:
    """A stand-in for OpenCV: a capture giving the frames in BGR, as cv2's do."""
    cv2 = types.ModuleType("cv2")

    class VideoCapture:
        def __init__(self, target: int | str) -> None:
            self.target, self._left = target, [f[..., ::-1].copy() for f in frames]

        def isOpened(self) -> bool:  # noqa: N802 (OpenCV's name)
            return self.target == 0

        def read(self) -> tuple[bool, np.ndarray | None]:
            return (True, self._left.pop(0)) if self._left else (False, None)

        def release(self) -> None:
            self._left = []

    cv2.VideoCapture = VideoCapture  # type: ignore[attr-defined]
    cv2.COLOR_BGR2RGB = 4  # type: ignore[attr-defined]
    cv2.cvtColor = lambda img, code: img[..., ::-1]  # type: ignore[attr-defined]
    return cv2


def test_an_opencv_capture_is_read_as_rgb(recorded: tuple[Recording, Path, Path],
                                          tmp_path: Path,
                                          monkeypatch: pytest.MonkeyPatch) -> None:
    rec, _, _ = recorded
    monkeypatch.setitem(sys.modules, "cv2", _fake_cv2(rec.frames[:30]))
    log = tmp_path / "cam.csv"
    assert main(["drive", "--camera", "cam:0", "--seed", str(SEED), "--out", str(log),
                 *SETS]) == 0
    assert [(float(r["forward"]), float(r["turn"])) for r in read_log(log)] == rec.commands[:30]
    assert main(["drive", "--camera", "cam:1", "--out", str(tmp_path / "x.csv")]) == 2


def test_without_opencv_a_camera_is_one_line(monkeypatch: pytest.MonkeyPatch,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setitem(sys.modules, "cv2", None)  # import cv2 -> ModuleNotFoundError
    for camera in ("cam:0", "http://192.168.0.113:8080/stream"):
        assert main(["drive", "--camera", camera]) == 2
        err = capsys.readouterr().err
        assert err == ("error: --camera: cam:N and stream URLs need OpenCV: "
                       "pip install 'patchsort[robot]'\n")


def test_without_pyserial_a_serial_driver_is_one_line(
        recorded: tuple[Recording, Path, Path], monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    _, folder, _ = recorded
    monkeypatch.setitem(sys.modules, "serial", None)
    assert main(["drive", "--camera", str(folder), "--driver", "serial:/dev/ttyUSB0"]) == 2
    assert capsys.readouterr().err == ("error: --driver: serial:DEV needs pyserial: "
                                       "pip install 'patchsort[robot]'\n")


def test_the_log_driver_writes_the_wheel_speeds(tmp_path: Path) -> None:
    config = Config.paper()
    wheels = DifferentialDrive.from_config(config)
    assert wheels.wheel_base == config.robots.width
    for name in ("log.csv", "log.jsonl"):
        path = tmp_path / name
        log = LogDriver(path, wheels)
        log.send(1.0, 0.0, 0, "straight")
        log.send(0.1 + 0.2, 1.0, 1, "colour_back_up")  # a float with a long repr
        log.send(-2.0, -3.0, 2, "escape")  # clipped as the simulation clips
        log.close()
        rows = ([json.loads(line) for line in path.read_text().splitlines()]
                if name.endswith(".jsonl") else read_log(path))
        half = config.robots.max_turn_rate * config.robots.width / 2
        want = [(0, "straight", 1.0, 0.0, 20.0, 0.0, 20.0, 20.0),
                (1, "colour_back_up", 0.1 + 0.2, 1.0, 6.000000000000001, 1.46,
                 6.000000000000001 - half, 6.000000000000001 + half),
                (2, "escape", -2.0, -3.0, -20.0, -1.46, -20.0 + half, -20.0 - half)]
        got = [(int(r["frame"]), r["behaviour"], *(float(r[k]) for k in (
            "forward", "turn", "speed_cm_s", "turn_rad_s", "left_cm_s", "right_cm_s")))
            for r in rows]
        assert [g[:2] for g in got] == [w[:2] for w in want]
        for g, w in zip(got, want, strict=True):
            assert g[2:] == pytest.approx(w[2:], abs=1e-12)
        assert got[1][2] == 0.1 + 0.2  # the controller's float, bit for bit


class LineServer:
    """A local TCP server thread keeping every line one client sends until it hangs up."""

    def __init__(self) -> None:
        self.sock = socket.create_server(("127.0.0.1", 0))
        self.port = self.sock.getsockname()[1]
        self.lines: list[str] = []
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self) -> None:
        conn, _ = self.sock.accept()
        with conn, conn.makefile("r", encoding="ascii") as f:
            self.lines = [line.rstrip("\n") for line in f]
        self.sock.close()

    def wait(self) -> list[str]:
        self.thread.join(timeout=10)
        assert not self.thread.is_alive()
        return self.lines


def test_the_tcp_driver_sends_wheel_percent_lines_and_stops() -> None:
    server = LineServer()
    wheels = DifferentialDrive(20.0, 1.46, 10.8)
    driver = TextProtocolDriver(tcp_link("127.0.0.1", server.port), wheels)
    for f, t in [(1.0, 0.0), (0.0, 1.0), (-1.0, -1.0), (0.5, 0.25)]:
        driver.send(f, t, 0, "x")  # (-1, -1): backing up clockwise, the right wheel fastest
    driver.close()
    top = 20.0 + 1.46 * 5.4
    assert server.wait() == [f"M {round(2000 / top)} {round(2000 / top)}",
                             f"M {round(-146 * 5.4 / top)} {round(146 * 5.4 / top)}",
                             "M -43 -100", f"M {round(100 * (10 - 0.365 * 5.4) / top)} "
                             f"{round(100 * (10 + 0.365 * 5.4) / top)}", "M 0 0"]


def test_drive_over_tcp_sends_the_trials_commands(recorded: tuple[Recording, Path, Path],
                                                  tmp_path: Path) -> None:
    rec, folder, _ = recorded
    server = LineServer()
    log = tmp_path / "tcp.csv"
    assert main(["drive", "--camera", str(folder), "--seed", str(SEED), "--driver",
                 f"tcp:127.0.0.1:{server.port}", "--max-frames", "25", "--out", str(log),
                 *SETS]) == 0
    wheels = DifferentialDrive.from_config(Config.paper())
    assert server.wait() == [f"M {a} {b}" for a, b in
                             (wheels.percent(f, t) for f, t in rec.commands[:25])] + ["M 0 0"]
    assert len(read_log(log)) == 25


class _Interrupted:
    """A camera whose user presses Ctrl-C at frame ``at``."""

    name = "interrupted"

    def __init__(self, frames: list[np.ndarray], at: int) -> None:
        self.frames, self.at, self.closed = frames, at, False

    def __iter__(self) -> Iterator[np.ndarray]:
        for k, f in enumerate(self.frames):
            if k == self.at:
                raise KeyboardInterrupt
            yield f

    def close(self) -> None:
        self.closed = True


class _Kept:
    def __init__(self) -> None:
        self.sent: list[tuple[float, float]] = []
        self.closed = False

    def send(self, forward: float, turn: float, frame: int, behaviour: str) -> None:
        self.sent.append((forward, turn))

    def close(self) -> None:
        self.closed = True


def test_ctrl_c_stops_cleanly(recorded: tuple[Recording, Path, Path]) -> None:
    rec, _, _ = recorded
    config = Config.paper().with_overrides({"experiment.seed": SEED})
    ctl = robot_controller(config, 0)
    perception = perception_for(config, ctl, palette_colour_model(config.pucks.colours),
                                camera_for(config).calibration)
    source, driver = _Interrupted(rec.frames, at=7), _Kept()
    result = drive(source, ctl, driver, perception)
    assert result.interrupted and source.closed and driver.closed
    assert driver.sent == rec.commands[:7] and len(result.steps) == 7


def _one_line_error(args: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    assert main(["drive", *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: ") and "Traceback" not in err
    return err


@pytest.mark.parametrize(("args", "flag"), [
    (["--camera", "no/such/place"], "--camera"),
    (["--camera", "cam:x"], "--camera"),
    (["--camera", "FRAMES", "--driver", "udp:1"], "--driver"),
    (["--camera", "FRAMES", "--driver", "tcp:localhost:0"], "--driver"),
    (["--camera", "FRAMES", "--driver", "tcp:localhost"], "--driver"),
    (["--camera", "FRAMES", "--max-frames", "0"], "--max-frames"),
    (["--camera", "FRAMES", "--robot", "3", *SETS], "--robot"),
    (["--camera", "FRAMES", "--seed", "-1"], "--seed"),
    (["--camera", "FRAMES", "--wheel-base", "0"], "--wheel-base"),
    (["--camera", "FRAMES", "--period", "-1"], "--period"),
    (["--camera", "FRAMES", "--controller", "nosuch"], "controller"),
    (["--camera", "FRAMES", "--out", "EXISTS"], "--out"),
    (["--camera", "SMALL"], "--camera"),
    (["--camera", "EMPTY"], "--camera"),
])
def test_bad_input_is_one_line(args: list[str], flag: str,
                               recorded: tuple[Recording, Path, Path], tmp_path: Path,
                               capsys: pytest.CaptureFixture[str]) -> None:
    _, folder, _ = recorded
    (tmp_path / "exists.csv").write_text("keep me\n")
    (tmp_path / "small").mkdir()
    Image.new("RGB", (10, 10)).save(tmp_path / "small" / "a.png")
    (tmp_path / "empty").mkdir()
    places = {"FRAMES": str(folder), "EXISTS": str(tmp_path / "exists.csv"),
              "SMALL": str(tmp_path / "small"), "EMPTY": str(tmp_path / "empty")}
    err = _one_line_error([places.get(a, a) for a in args], capsys)
    assert flag in err
    assert (tmp_path / "exists.csv").read_text() == "keep me\n"
    if "--out" not in args:  # nothing written: a log named is not created by a refused run
        assert main(["drive", *[places.get(a, a) for a in args], "--out",
                     str(tmp_path / "new.csv")]) == 2
        assert not (tmp_path / "new.csv").exists()


def test_a_refused_connection_is_one_line(recorded: tuple[Recording, Path, Path],
                                          capsys: pytest.CaptureFixture[str]) -> None:
    _, folder, _ = recorded
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    err = _one_line_error(["--camera", str(folder), "--driver", f"tcp:127.0.0.1:{port}"],
                          capsys)
    assert "cannot connect" in err


def test_open_source_reads_a_folder_in_name_order(tmp_path: Path) -> None:
    for k, name in enumerate(["b.png", "a.jpg", "c.PNG", "notes.txt"]):
        if name.endswith("txt"):
            (tmp_path / name).write_text("x")
        else:
            Image.new("RGB", (4, 3), (50 + 100 * k, 0, 0)).save(tmp_path / name, quality=95)
    source = open_source(str(tmp_path))
    reds = [int(f[0, 0, 0]) for f in source]  # JPEG is lossy: near its colour
    assert reds == pytest.approx([150, 50, 250], abs=8)
    assert all(f.shape == (3, 4, 3) for f in source)


README_EXAMPLE = "python examples/robot_view.py --seed 3 --steps 100 --out view"
README_DRIVES = ["drive --camera view/frames --seed 3 --out drive.csv",
                 "drive --camera view/view.mkv --seed 3 --max-frames 3"]
README_TCP = "drive --camera view/frames --seed 3 --driver tcp:127.0.0.1:9000 --max-frames 5"


def test_the_readme_commands_run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                 capsys: pytest.CaptureFixture[str]) -> None:
    """The "Driving a robot" commands, with the outputs its comments show."""
    root = Path(__file__).resolve().parents[1]
    readme = (root / "README.md").read_text()
    monkeypatch.chdir(tmp_path)
    assert README_EXAMPLE in readme
    argv = [sys.executable, str(root / README_EXAMPLE.split()[1]), *README_EXAMPLE.split()[2:]]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(root / "src"), *filter(None, [os.environ.get("PYTHONPATH")])])}
    subprocess.run(argv, check=True, capture_output=True, env=env)
    for command in README_DRIVES:
        assert f"patchsort {command}" in readme
        assert main(command.split()) == 0
    err = capsys.readouterr().err
    assert "# 100 frames, 12 of them blind steps" in readme and "12 blind steps" in err
    logged = [",".join(line.split(",")[:4]) for line in
              Path("drive.csv").read_text().splitlines()]
    assert logged == Path("view/commands.csv").read_text().splitlines()  # "same"
    assert f"patchsort {README_TCP}" in readme
    server = LineServer()
    assert main(README_TCP.replace("9000", str(server.port)).split()) == 0
    assert f"# {' / '.join(server.wait())}" in readme
