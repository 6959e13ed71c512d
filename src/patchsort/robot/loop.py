"""The robot loop: per camera frame, segment -> percept -> controller -> driver.

One frame is one control step, stepped as ``Simulation.step`` steps a robot: the
controller is asked ``wants_percept()``; if it wants one, the frame is segmented into our
label image (``camera.segment``) and measured by the trial's sensor (``Sensor.percepts``),
else (a blind cycle being replayed: backing up, turning) it acts on None and the frame is
read but not looked at, as the simulation skips that robot's render. The frame is read
either way, so the camera and the controller's clock stay in step. Controllers are
stateful and draw random numbers; ``robot_controller`` builds one with the generator robot
I of a trial of the config's seed has (``trial_generators``) and the facts the simulation
gives controllers (``controller_facts``), so a trial's frames, driven here, give that
trial's commands (tests/test_drive.py).

Ctrl-C ends the loop between frames: the source and the driver are closed (a line
protocol driver sends its stop command) and the steps done are returned.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from patchsort.camera.calibration import Calibration
from patchsort.camera.segment import ColourModel, segment
from patchsort.camera.sensor import Sensor
from patchsort.config import Config, ConfigError
from patchsort.control.base import Controller, wants_local_map
from patchsort.control.registry import make_controller
from patchsort.percept import Percept
from patchsort.robot.drivers import Driver
from patchsort.robot.sources import FrameSource
from patchsort.simulation import controller_facts, trial_generators


def robot_controller(config: Config, robot: int = 0) -> Controller:
    """A new controller of ``config`` with robot ``robot``'s generator of a trial of
    ``config.experiment.seed`` (streams do not depend on the robot count) and the camera's
    facts: the controller that robot starts the trial with."""
    rng = trial_generators(config.experiment.seed, robot + 1)[2][robot]
    return make_controller(config, rng, controller_facts(config))


class Perception:
    """RGB frame -> percept, with a colour model and the camera's (or a real robot's)
    calibration; local maps are built when the controller reads them."""

    def __init__(self, config: Config, model: ColourModel, calibration: Calibration,
                 local_map: bool = False) -> None:
        self.model, self.calibration = model, calibration
        self.sensor = Sensor(config, local_map=local_map, calibration=calibration)

    def percept(self, rgb: np.ndarray, frame: int, source: str) -> Percept:
        """The percept of one frame; one of another size than the camera is one line."""
        cal = self.calibration
        if rgb.shape != (*cal.shape, 3):
            raise ConfigError(f"--camera: {source}: frame {frame} is {rgb.shape[1]} x "
                              f"{rgb.shape[0]}, the camera {cal.width} x {cal.height} (set "
                              "camera.width and camera.height, or give a --calibration)")
        labels = segment(rgb, self.model, cal)
        return self.sensor.percepts(labels[None])[0]


def perception_for(config: Config, controller: Controller, model: ColourModel,
                   calibration: Calibration) -> Perception:
    """A ``Perception`` building local maps exactly when ``controller`` reads them."""
    return Perception(config, model, calibration, local_map=wants_local_map(controller))


@dataclass(frozen=True, slots=True)
class Step:
    """One frame's decision: the command as the controller gave it (not clipped)."""

    frame: int
    behaviour: str
    forward: float
    turn: float
    sensed: bool  # whether the controller read this frame (False: a blind step)


@dataclass(slots=True)
class DriveResult:
    steps: list[Step] = field(default_factory=list)
    interrupted: bool = False  # Ctrl-C ended it
    seconds: float = 0.0


Progress = Callable[[int, float], None]


def drive(source: FrameSource, controller: Controller, driver: Driver,
          perception: Perception, *, max_frames: int | None = None, period: float = 0.0,
          progress: Progress | None = None) -> DriveResult:
    """Run the loop until the source ends, ``max_frames`` frames or Ctrl-C.

    Args:
        source: the camera; closed at the end.
        controller: stepped once per frame (module docstring).
        driver: given every command; closed at the end, also after Ctrl-C or an error.
        perception: frame -> percept.
        max_frames: stop after this many frames (None: until the source ends).
        period: at least this many seconds per step (0: as fast as frames come; a live
            robot at the simulation's pace: ``physics.dt * physics.substeps``).
        progress: called as ``progress(frames_done, seconds)`` after every frame.
    """
    result = DriveResult()
    t0 = time.perf_counter()
    try:
        for k, rgb in enumerate(source):
            if max_frames is not None and k >= max_frames:
                break
            start = time.perf_counter()
            sensed = controller.wants_percept()
            percept = perception.percept(rgb, k, source.name) if sensed else None
            forward, turn = controller.act(percept)
            driver.send(forward, turn, k, controller.behaviour)
            result.steps.append(Step(k, controller.behaviour, float(forward), float(turn),
                                     sensed))
            if progress is not None:
                progress(k + 1, time.perf_counter() - t0)
            if period > 0:
                time.sleep(max(0.0, period - (time.perf_counter() - start)))
    except KeyboardInterrupt:
        result.interrupted = True
    finally:
        result.seconds = time.perf_counter() - t0
        try:
            source.close()
        finally:
            driver.close()
    return result
