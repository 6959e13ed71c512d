"""Drivers: where the loop's commands go. A log, and a text line protocol over TCP or serial.

A driver takes one command per frame: ``send(forward, turn, frame, behaviour)``, forward and
turn as a controller gives them (in [-1, 1] once clipped, as the simulation clips them),
the frame index and the behaviour in control (for logs; a motor link ignores them), and
``close()`` at the end, also after Ctrl-C.

The wheels. The simulation drives a robot by a force and a torque (the authors' code,
``Robot.move``), not by wheels, and the config has no wheel geometry: it has the settled
speeds at full command, ``robots.max_speed`` (cm/s) and ``robots.max_turn_rate`` (rad/s).
``DifferentialDrive`` turns (forward, turn) into those speeds, v = forward * max_speed and
omega = turn * max_turn_rate, and into the two wheel (track) speeds of a differential
drive, v -/+ omega * B / 2, with B the wheel base: ``--wheel-base`` or, by default, the
hull width ``robots.width`` (10.8 cm, the paper's; the SRV-1's tracks run along its hull,
the code's ``Robot.java`` has it 11.3 cm wide). It is a kinematic model only: a real robot
needs its own wheel speed calibration to reach these speeds.

The line protocol (``TextProtocolDriver``). The authors' repository (BOTSlab/PuckSwarm, as
stored) holds no SRV-1 link: only the simulator, the SRV-1 calibration data
(``data/srv1/grid_calib/``) and the robot's size (``src/arena/Robot.java`` lines 41-42,
``SRV_LENGTH = 22``, ``SRV_WIDTH = 11.3``). So the protocol here is a documented plain one
in the SRV-1's spirit (one short ASCII motor command per control step, left and right
speeds): ``M <left> <right>\\n``, signed integer percent of the fastest wheel speed any
command asks for (``DifferentialDrive.top``), -100..100, left before right; ``M 0 0`` is
sent on close so the robot stops. Nothing is read back (the link is write-only; a robot
that answers fills a buffer the OS discards on close). A bridge on the robot maps it to
its motors (for an SRV-1, to its own binary ``M`` command).
"""

from __future__ import annotations

import csv
import json
import socket
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any, Protocol

from patchsort.config import Config, ConfigError


class Driver(Protocol):
    """What the loop drives through: one ``send`` per frame, ``close`` at the end."""

    def send(self, forward: float, turn: float, frame: int, behaviour: str) -> None: ...

    def close(self) -> None: ...


def _clip(x: float) -> float:
    return -1.0 if x < -1.0 else 1.0 if x > 1.0 else float(x)


@dataclass(frozen=True, slots=True)
class DifferentialDrive:
    """Kinematics of a differential drive at the simulation's full-command speeds.

    Attributes:
        max_speed: cm/s at forward = 1 (``robots.max_speed``).
        max_turn_rate: rad/s at turn = 1, counter-clockwise (``robots.max_turn_rate``).
        wheel_base: cm between the left and right wheels' (tracks') contact lines.
    """

    max_speed: float
    max_turn_rate: float
    wheel_base: float

    @classmethod
    def from_config(cls, config: Config, wheel_base: float | None = None) -> DifferentialDrive:
        """The config's speeds; the wheel base given, else the hull width."""
        base = config.robots.width if wheel_base is None else float(wheel_base)
        return cls(config.robots.max_speed, config.robots.max_turn_rate, base)

    def speeds(self, forward: float, turn: float) -> tuple[float, float]:
        """(v cm/s, omega rad/s) of a command, clipped to [-1, 1] as the simulation does."""
        return _clip(forward) * self.max_speed, _clip(turn) * self.max_turn_rate

    def wheels(self, forward: float, turn: float) -> tuple[float, float]:
        """(left, right) wheel speeds, cm/s; a left turn (turn > 0) speeds the right wheel."""
        v, omega = self.speeds(forward, turn)
        half = omega * self.wheel_base / 2
        return v - half, v + half

    @property
    def top(self) -> float:
        """The fastest wheel speed any command asks for (full forward and full turn), cm/s."""
        return self.max_speed + self.max_turn_rate * self.wheel_base / 2

    def percent(self, forward: float, turn: float) -> tuple[int, int]:
        """(left, right) as integer percent of ``top``, -100..100."""
        left, right = self.wheels(forward, turn)
        return round(100 * left / self.top), round(100 * right / self.top)


LOG_COLUMNS = ("frame", "behaviour", "forward", "turn", "speed_cm_s", "turn_rad_s",
               "left_cm_s", "right_cm_s")


class LogDriver:
    """One line per frame: CSV (header ``LOG_COLUMNS``) or, for a ``.jsonl`` file, JSON
    lines. Forward and turn are written as Python's shortest round-trip repr, so a log read
    back gives the controller's floats bit for bit; each line is flushed, so a log of a run
    stopped by Ctrl-C or a crash is whole up to its last frame. A file is created with the
    first line: a run refused at its first frame writes none.

    Args:
        out: an open text stream (stdout), or a path to create.
        drive: the wheel model for the speed columns.
    """

    def __init__(self, out: IO[str] | Path, drive: DifferentialDrive) -> None:
        self.drive = drive
        self.json = isinstance(out, Path) and out.suffix == ".jsonl"
        self._path = out if isinstance(out, Path) else None
        self._stream = None if isinstance(out, Path) else out
        self._csv: Any = None

    def _open(self) -> IO[str]:
        """The stream, opened (a file: created) on the first line, so a run that fails
        before its first command leaves no file behind."""
        if self._stream is None:
            assert self._path is not None
            self._stream = self._path.open("w", encoding="utf-8", newline="")
        if self._csv is None and not self.json:
            self._csv = csv.writer(self._stream, lineterminator="\n")
            self._csv.writerow(LOG_COLUMNS)
        return self._stream

    def send(self, forward: float, turn: float, frame: int, behaviour: str) -> None:
        out = self._open()
        v, omega = self.drive.speeds(forward, turn)
        row = (frame, behaviour, float(forward), float(turn), v, omega,
               *self.drive.wheels(forward, turn))
        if self.json:
            out.write(json.dumps(dict(zip(LOG_COLUMNS, row, strict=True))) + "\n")
        else:
            self._csv.writerow(row[:2] + tuple(repr(x) for x in row[2:]))
        out.flush()

    def close(self) -> None:
        if self._stream is None:
            return
        if self._path is not None:
            self._stream.close()
        else:
            self._stream.flush()


class Link(Protocol):
    """A byte pipe to a robot: a TCP socket or a serial port."""

    def write(self, data: bytes) -> Any: ...

    def close(self) -> None: ...


class _SocketLink:
    def __init__(self, sock: socket.socket) -> None:
        self._sock = sock

    def write(self, data: bytes) -> None:
        self._sock.sendall(data)

    def close(self) -> None:
        self._sock.close()


class TextProtocolDriver:
    """``M <left> <right>\\n`` per frame over a link (module docstring); ``M 0 0`` on close."""

    def __init__(self, link: Link, drive: DifferentialDrive) -> None:
        self.link, self.drive = link, drive

    @staticmethod
    def line(left: int, right: int) -> bytes:
        return f"M {left} {right}\n".encode("ascii")

    def send(self, forward: float, turn: float, frame: int, behaviour: str) -> None:
        self.link.write(self.line(*self.drive.percent(forward, turn)))

    def close(self) -> None:
        try:
            self.link.write(self.line(0, 0))
        except OSError:
            pass  # the link is gone already: nothing more to stop
        finally:
            self.link.close()


class Tee:
    """Several drivers as one (a robot link and its log)."""

    def __init__(self, drivers: list[Driver]) -> None:
        self.drivers = drivers

    def send(self, forward: float, turn: float, frame: int, behaviour: str) -> None:
        for d in self.drivers:
            d.send(forward, turn, frame, behaviour)

    def close(self) -> None:
        for d in self.drivers:
            d.close()


def tcp_link(host: str, port: int, timeout: float = 5.0) -> Link:
    """A TCP connection; refused or timed out is one ``--driver`` line."""
    try:
        sock = socket.create_connection((host, port), timeout=timeout)
    except OSError as err:
        raise ConfigError(f"--driver: tcp:{host}:{port}: cannot connect "
                          f"({err.strerror or type(err).__name__})") from None
    sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)  # a command a line, now
    return _SocketLink(sock)


def serial_link(device: str, baud: int) -> Link:
    """A serial port through pyserial (optional: the robot extra), imported only here."""
    try:
        import serial
    except ModuleNotFoundError:
        raise ConfigError("--driver: serial:DEV needs pyserial: "
                          "pip install 'patchsort[robot]'") from None
    try:
        port: Link = serial.Serial(device, baudrate=baud, timeout=1.0)
    except (OSError, ValueError, serial.SerialException) as err:
        raise ConfigError(f"--driver: serial:{device}: cannot open it ({err})") from None
    return port


def parse_driver_spec(spec: str) -> tuple[str, str, int]:
    """``log`` | ``tcp:HOST:PORT`` | ``serial:DEV`` -> (kind, host or device, port): the
    check the command runs before anything is opened or written."""
    if spec == "log":
        return "log", "", 0
    if spec.startswith("tcp:"):
        host, _, port = spec.removeprefix("tcp:").rpartition(":")
        if not host or not port.isdigit() or not 1 <= int(port) <= 65535:
            raise ConfigError(f"--driver: {spec}: tcp:HOST:PORT takes a host and a port "
                              "1..65535")
        return "tcp", host, int(port)
    if spec.startswith("serial:") and spec.removeprefix("serial:"):
        return "serial", spec.removeprefix("serial:"), 0
    raise ConfigError(f"--driver: {spec}: must be log, tcp:HOST:PORT or serial:DEV")


def open_driver(spec: str, drive: DifferentialDrive, log: Path | None = None,
                baud: int = 115200) -> Driver:
    """The driver ``--driver`` names; ``log`` writes to ``log`` or stdout, a link also logs
    to ``log`` when one is given."""
    kind, where, port = parse_driver_spec(spec)
    if kind == "log":
        return LogDriver(sys.stdout if log is None else log, drive)
    link = tcp_link(where, port) if kind == "tcp" else serial_link(where, baud)
    robot = TextProtocolDriver(link, drive)
    return robot if log is None else Tee([robot, LogDriver(log, drive)])
