"""One trial in motion: the tick sense -> decide -> drive -> physics x substeps.

>>> from patchsort import Config, Simulation
>>> sim = Simulation(Config.paper().with_overrides({"controller.name": "wander"}), seed=7)
>>> sim.step(10)
>>> sim.state().step
10
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from patchsort.config import Config
from patchsort.control.base import Controller, make_controller, wants_local_map, wants_percept
from patchsort.metrics import metric_columns, metric_row, sorting_metrics
from patchsort.percept import Percept
from patchsort.world.arena import initial_layout
from patchsort.world.physics import PhysicsWorld, held_pucks
from patchsort.world.state import WorldState

Observer = Callable[["Simulation"], None]


class SectionClock:
    """Accumulates wall time per named section of the tick (for ``patchsort bench``).

    ``lap(name)`` charges the time since the previous lap to ``name``.
    """

    def __init__(self) -> None:
        self.totals: dict[str, float] = {}
        self._last = time.perf_counter()

    def lap(self, name: str) -> None:
        now = time.perf_counter()
        self.totals[name] = self.totals.get(name, 0.0) + now - self._last
        self._last = now

    def restart(self) -> None:
        self.totals.clear()
        self._last = time.perf_counter()


def trial_generators(seed: int, n_robots: int) -> tuple[np.random.Generator,
                                                        np.random.Generator,
                                                        list[np.random.Generator]]:
    """Independent generators from the trial seed: puck placement, robot placement, and one
    per robot for its behaviours (``SeedSequence.spawn``, so streams never overlap)."""
    root = np.random.SeedSequence(seed)
    placement, *robots = root.spawn(1 + n_robots)
    pucks, poses = placement.spawn(2)
    return (np.random.default_rng(pucks), np.random.default_rng(poses),
            [np.random.default_rng(s) for s in robots])


class Simulation:
    """A seeded trial: world, cameras, controllers and the metrics log.

    Args:
        config: the trial's configuration.
        seed: the trial seed; defaults to ``config.experiment.seed``.
    """

    def __init__(self, config: Config, seed: int | None = None) -> None:
        self.config = config
        self.seed = config.experiment.seed if seed is None else int(seed)
        puck_rng, pose_rng, robot_rngs = trial_generators(self.seed, config.robots.count)
        self.world = PhysicsWorld(config, initial_layout(config, puck_rng, pose_rng))
        self.controllers: list[Controller] = [make_controller(config, r) for r in robot_rngs]
        self.steps_done = 0
        self.observers: list[Observer] = []
        self.log: list[list[float]] = []
        self._state: WorldState | None = None
        self._sensor: Any = None
        self._percepts: list[Percept] | None = None
        self._needs_percepts = any(c.needs_percept for c in self.controllers)
        self._needs_local_maps = any(wants_local_map(c) for c in self.controllers)
        #: set to a ``SectionClock`` to split the time of each step into its parts
        self.clock: SectionClock | None = None
        #: skip the frames of robots whose controller will not read them this step (the
        #: trial is the same bit for bit; False renders every robot every step)
        self.skip_blind_frames = True
        #: robot frames not rendered because their controller would not read them
        self.frames_skipped = 0
        #: (step of the state, robots) of the frames the sensor rendered last
        self.last_frames: tuple[int, tuple[int, ...]] = (-1, ())
        self._log_now()

    # ---- the tick ------------------------------------------------------------
    def step(self, n: int = 1) -> None:
        """Advance ``n`` control steps."""
        for _ in range(n):
            self._tick()

    def _tick(self) -> None:
        clock = self.clock
        if clock:
            clock.lap("rest")
        if self._needs_percepts:
            percepts: list[Percept | None] = self._sense_wanted(clock)
        else:
            percepts = [None] * len(self.controllers)
        commands = [c.act(p) for c, p in zip(self.controllers, percepts, strict=True)]
        if clock:
            clock.lap("behaviours")
        self.world.set_drive(commands)
        for _ in range(self.config.physics.substeps):
            self.world.step()
        self.steps_done += 1
        self._state = None
        self._percepts = None
        if clock:
            clock.lap("physics")
        if self.steps_done % self.config.metrics.log_every == 0:
            self._log_now()
            if clock:
                clock.lap("metrics")
        for obs in self.observers:
            obs(self)

    def _sense_wanted(self, clock: SectionClock | None) -> list[Percept | None]:
        """Percepts for the controllers whose next ``act`` reads one; None for the others
        (a robot replaying a planned cycle), whose frames are not rendered at all."""
        want = [i for i, c in enumerate(self.controllers) if wants_percept(c)]
        if (not self.skip_blind_frames or len(want) == len(self.controllers)
                or self._percepts is not None):  # all wanted, or all rendered already
            return list(self._sense(clock))
        self.frames_skipped += len(self.controllers) - len(want)
        out: list[Percept | None] = [None] * len(self.controllers)
        if want:
            for i, p in zip(want, self._render_and_perceive(clock, want), strict=True):
                out[i] = p
        return out

    def _sense(self, clock: SectionClock | None) -> list[Percept]:
        """This step's percepts of every robot (rendered once per state)."""
        if self._percepts is None:
            self._percepts = self._render_and_perceive(clock, None)
        return self._percepts

    def _render_and_perceive(self, clock: SectionClock | None,
                             which: list[int] | None) -> list[Percept]:
        """Render the frames of robots ``which`` (None: all) of the state now and measure
        them, timing snapshot, rendering and vision apart when profiling."""
        state = self.state()
        if clock:
            clock.lap("snapshot")
        self.sensor.render(state, which)
        robots = range(len(self.controllers)) if which is None else which
        self.last_frames = (state.step, tuple(robots))
        if clock:
            clock.lap("render")
        percepts: list[Percept] = self.sensor.perceive()
        if clock:
            clock.lap("vision")
        return percepts

    # ---- reading -------------------------------------------------------------
    def state(self) -> WorldState:
        """The world now (cached until the next step)."""
        if self._state is None:
            self._state = self.world.snapshot(self.steps_done)
        return self._state

    @property
    def sensor(self) -> Any:
        """The robots' cameras and vision, built on first use (compiles kernels once)."""
        if self._sensor is None:
            from patchsort.vision import Sensor

            self._sensor = Sensor(self.config, local_map=self._needs_local_maps)
        return self._sensor

    def percepts(self) -> list[Percept]:
        """Every robot's percept of the current state (rendered once per state; a step
        that skipped robots' frames renders the whole set anew when asked)."""
        return self._sense(None)

    def carrying(self) -> list[int | None]:
        """Carried colour per robot as its camera reports it (the robot's own belief)."""
        if not camera_available():
            return self.carrying_truth()
        return [p.carrying for p in self.percepts()]

    def carrying_truth(self) -> list[int | None]:
        """Carried colour per robot from the physics (for tests against the camera)."""
        st = self.state()
        held = held_pucks(st, self.world.geometry)
        return [int(st.puck_colour[h[0]]) if h else None for h in held]

    def behaviours(self) -> list[str]:
        return [c.behaviour for c in self.controllers]

    def _log_now(self) -> None:
        st = self.state()
        m = sorting_metrics(st.puck_xy, st.puck_colour, self.config)
        self.log.append([float(self.steps_done), *metric_row(m)])

    def metrics_columns(self) -> list[str]:
        return ["step", *metric_columns(self.config.pucks.colours)]

    def final_state(self) -> dict[str, Any]:
        """The current state in the ``final_state.json`` form (cm, radians, centre origin)."""
        st = self.state()
        names = st.colours
        carrying = self.carrying()
        return {
            "step": st.step,
            "pucks": [{"x": float(x), "y": float(y), "colour": names[int(c)]}
                      for (x, y), c in zip(st.puck_xy, st.puck_colour, strict=True)],
            "robots": [{"x": float(x), "y": float(y), "heading": float(h),
                        "carrying": None if c is None else names[c], "behaviour": b}
                       for (x, y), h, c, b in zip(st.robot_xy, st.robot_heading, carrying,
                                                  self.behaviours(), strict=True)],
        }


def camera_available() -> bool:
    """Whether the camera and vision modules are installed in this build."""
    import importlib.util

    return importlib.util.find_spec("patchsort.vision") is not None
