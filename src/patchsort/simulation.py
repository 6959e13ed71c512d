"""One trial in motion: the tick as three public phases, sense -> decide -> advance.

``sense`` renders the robots' cameras of the state now and measures them into percepts
(once per state, and only for the robots asked for); ``decide`` hands the percepts to the
controllers for their commands; ``advance`` sets the drive, runs the physics substeps and
logs the metrics. ``step`` loops the three with the robots the controllers want, and an
outside policy calls ``sense`` and ``advance`` around its own decision. The physics is a
``World`` (``world/protocol.py``); the controllers are built from the config and the facts
the camera derives for them (``controller_facts``: tau_match, the lone-puck areas), so
control/ needs no camera and the config stays the user's.

>>> from patchsort import Config, Simulation
>>> sim = Simulation(Config.paper().with_overrides({"controller.name": "wander"}), seed=7)
>>> sim.step(10)
>>> sim.state().step
10
>>> sensed = sim.sense([0])
>>> sim.advance([(1.0, 0.0)] * sim.config.robots.count)
>>> sim.steps_done
11
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, cast

import numpy as np

from patchsort.config import Config
from patchsort.control.base import Command, Controller, wants_local_map
from patchsort.control.registry import controller_factory, make_controller
from patchsort.metrics import metric_columns, metric_row, sorting_metrics
from patchsort.percept import NO_FACTS, Percept, SensorFacts
from patchsort.world.arena import initial_layout
from patchsort.world.physics import PhysicsWorld, held_pucks
from patchsort.world.protocol import World
from patchsort.world.state import WorldState

Observer = Callable[["Simulation"], None]


class SectionClock:
    """Accumulates wall time per named section of the tick (for ``patchsort bench``).

    The phases time their parts in ``with clock.section(name):`` blocks ("snapshot",
    "render", "vision" in ``sense``, "behaviours" in ``decide``, "physics" and "metrics" in
    ``advance``); ``totals`` adds "rest", the time between sections (observers, the loop).
    Sections do not nest.
    """

    def __init__(self) -> None:
        self._sums: dict[str, float] = {}
        self.restart()

    def restart(self) -> None:
        """Forget everything measured; time starts now."""
        self._sums.clear()
        self._start = self._end = time.perf_counter()

    def section(self, name: str) -> _Section:
        """A context that charges the time spent inside it to ``name``."""
        return _Section(self, name)

    @property
    def totals(self) -> dict[str, float]:
        """Seconds per section, and "rest": from the restart to the end of the last section,
        the time no section took."""
        out = dict(self._sums)
        out["rest"] = max(0.0, self._end - self._start - sum(self._sums.values()))
        return out


class _Section:
    __slots__ = ("_clock", "_name", "_t0")

    def __init__(self, clock: SectionClock, name: str) -> None:
        self._clock, self._name, self._t0 = clock, name, 0.0

    def __enter__(self) -> None:
        self._t0 = time.perf_counter()

    def __exit__(self, *exc: object) -> None:
        now = time.perf_counter()
        sums = self._clock._sums
        sums[self._name] = sums.get(self._name, 0.0) + now - self._t0
        self._clock._end = now


_UNTIMED = contextlib.nullcontext()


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


def controller_facts(config: Config) -> SensorFacts:
    """What the camera tells the configured controller (``SensorFacts``), derived once per
    camera config (``camera.facts``) and passed to every controller as it is built; the
    config is not written to, so the controllers read the user's config and these facts.

    Derived only where the config leaves the value unset and the controller may read it:

    - tau_match and tau_no_match, unless the config sets tau_match (the behaviour then
      takes tau_no_match = 2 * tau_match itself) or the controller class never reads
      percepts (``wander``): deriving builds the camera's calibration, seconds that such a
      trial would not spend;
    - the lone-puck blob areas by range, for a controller class that counts pucks in blobs
      (``needs_puck_area``: bhd, probseek, cachecons), unless the config sets
      ``controller.clusters.area_of_one`` or ``area_by_range``;
    - colour-seek's hysteresis in the camera's pixels, for a controller that reads percepts.

    Resolved here, outside control/, so the controllers never import the camera.
    """
    cb, cl = config.controller.colour_back_up, config.controller.clusters
    factory = controller_factory(config.controller.name)
    cls = factory if isinstance(factory, type) and issubclass(factory, Controller) else None
    sees = cls is None or cls.needs_percept
    thresholds = cb.tau_match is None and sees
    puck_area = (cls is not None and cls.needs_puck_area
                 and cl.area_of_one is None and cl.area_by_range is None)
    if not (sees or puck_area):
        return NO_FACTS
    from patchsort.camera.facts import sensor_facts

    return sensor_facts(config, thresholds=thresholds, puck_area=puck_area)


@dataclass(frozen=True, slots=True)
class Sensed:
    """What ``Simulation.sense`` saw of one state.

    Attributes:
        step: the step of the state the percepts are of (``decide`` checks it).
        percepts: per robot, its percept, or None for a robot not sensed.
        labels: (n_robots, H, W) uint8 label images when asked for (zero for robots not
            sensed; a copy, kept valid after the next step), else None.
    """

    step: int
    percepts: list[Percept | None]
    labels: np.ndarray | None = None


class Simulation:
    """A seeded trial: world, cameras, controllers and the metrics log.

    One control step is three public phases, which ``step`` loops:
    ``advance(decide(sense(wanted())))``. An outside policy (an RL environment) calls
    ``sense`` for the robots it drives, computes its own commands and calls ``advance``;
    rendering more robots than the controllers want changes nothing in the trial (sensing
    is pure).

    Args:
        config: the trial's configuration.
        seed: the trial seed; defaults to ``config.experiment.seed``.
    """

    def __init__(self, config: Config, seed: int | None = None) -> None:
        self.config = config
        self.seed = config.experiment.seed if seed is None else int(seed)
        puck_rng, pose_rng, robot_rngs = trial_generators(self.seed, config.robots.count)
        self.world: World = PhysicsWorld(config, initial_layout(config, puck_rng, pose_rng))
        #: what the camera told the controllers (``controller_facts``: derived thresholds
        #: and lone-puck areas); they read the config itself for everything else
        self.facts = controller_facts(config)
        self.controllers: list[Controller] = [make_controller(config, r, self.facts)
                                              for r in robot_rngs]
        self.steps_done = 0
        self.observers: list[Observer] = []
        self.log: list[list[float]] = []
        self._state: WorldState | None = None
        self._sensor: Any = None
        self._seen: dict[int, Percept] = {}  # percepts of the current state, by robot
        self._needs_percepts = any(c.needs_percept for c in self.controllers)
        self._needs_local_maps = any(wants_local_map(c) for c in self.controllers)
        #: set to a ``SectionClock`` to split the time of each step into its parts
        self.clock: SectionClock | None = None
        #: skip the frames of robots whose controller will not read them this step (the
        #: trial is the same bit for bit; False renders every robot every step)
        self.skip_blind_frames = True
        #: robot frames of past states never rendered (no controller would read them and
        #: nothing else asked), counted when controllers read percepts at all
        self.frames_skipped = 0
        #: (step of the state, robots) of the frames the sensor holds of the latest state
        #: it rendered
        self.last_frames: tuple[int, tuple[int, ...]] = (-1, ())
        self._log_now()

    # ---- the tick: sense -> decide -> advance ---------------------------------
    def step(self, n: int = 1) -> None:
        """Advance ``n`` control steps, the controllers deciding."""
        for _ in range(n):
            self.advance(self.decide(self.sense(self.wanted())))

    def wanted(self) -> list[int]:
        """The robots whose controller reads a percept this step: all of them when
        ``skip_blind_frames`` is False, none when no controller reads percepts at all
        (``wander``), else those not replaying a planned cycle (``wants_percept``)."""
        if not self._needs_percepts:
            return []
        if not self.skip_blind_frames:
            return list(range(len(self.controllers)))
        return [i for i, c in enumerate(self.controllers) if c.wants_percept()]

    def sense(self, which: Sequence[int] | None = None, *, labels: bool = False) -> Sensed:
        """Percepts of robots ``which`` (None: every robot) of the state now.

        Each robot's frame is rendered at most once per state: a later call for the same
        state reuses it, and renders only the robots it has not seen yet.

        Args:
            which: robot indices to sense.
            labels: also return the label images of those robots.
        """
        n = len(self.controllers)
        robots = list(range(n)) if which is None else sorted({int(i) for i in which})
        if robots and not 0 <= robots[0] <= robots[-1] < n:
            raise IndexError(f"sense: robot indices must be in 0..{n - 1}, got {robots}")
        missing = [i for i in robots if i not in self._seen]
        if missing:
            self._render_and_perceive(missing)
        percepts: list[Percept | None] = [None] * n
        for i in robots:
            percepts[i] = self._seen[i]
        images = None
        if labels:
            images = np.zeros((n, *self.sensor.calibration.shape), dtype=np.uint8)
            images[robots] = self.sensor.labels[robots]
        return Sensed(self.steps_done, percepts, images)

    def decide(self, sensed: Sensed) -> list[Command]:
        """The controllers' commands for this step from ``sensed`` (a robot's percept may be
        None only when its controller does not want one). Advances the controllers' state
        and their random draws: call it once per step, or not at all when an outside policy
        drives."""
        if sensed.step != self.steps_done:
            raise ValueError(f"decide: percepts of step {sensed.step}, but the world is at "
                             f"step {self.steps_done}")
        with self._timed("behaviours"):
            return [c.act(p) for c, p in zip(self.controllers, sensed.percepts, strict=True)]

    def advance(self, commands: Sequence[Command] | np.ndarray) -> None:
        """Drive with ``commands`` (one (forward, turn) per robot, clipped to [-1, 1]), run
        the physics substeps, log the metrics when due and call the observers."""
        with self._timed("physics"):
            self.world.set_drive(commands)
            for _ in range(self.config.physics.substeps):
                self.world.step()
        if self._needs_percepts:
            self.frames_skipped += len(self.controllers) - len(self._seen)
        self.steps_done += 1
        self._state = None
        self._seen = {}
        if self.steps_done % self.config.metrics.log_every == 0:
            with self._timed("metrics"):
                self._log_now()
        for obs in self.observers:
            obs(self)

    def _render_and_perceive(self, robots: list[int]) -> None:
        """Render the frames of ``robots`` of the state now and measure them, timing
        snapshot, rendering and vision apart when profiling."""
        with self._timed("snapshot"):
            state = self.state()
        n = len(self.controllers)
        with self._timed("render"):
            # all robots at once: the renderer's whole-swarm path
            self.sensor.render(state, None if len(robots) == n else robots)
        with self._timed("vision"):
            percepts: list[Percept] = self.sensor.perceive()
        self._seen.update(zip(robots, percepts, strict=True))
        self.last_frames = (state.step, tuple(sorted(self._seen)))

    def _timed(self, name: str) -> contextlib.AbstractContextManager[None]:
        return _UNTIMED if self.clock is None else self.clock.section(name)

    # ---- reading -------------------------------------------------------------
    def state(self) -> WorldState:
        """The world now (cached until the next step)."""
        if self._state is None:
            self._state = self.world.snapshot(self.steps_done)
        return self._state

    @property
    def sensor(self) -> Any:
        """The robots' cameras and vision, built on first use (compiles kernels once). Their
        kernels run on one thread unless ``PATCHSORT_THREADS`` asks for more
        (``camera.threads``: threads oversubscribe a busy machine)."""
        if self._sensor is None:
            from patchsort.camera.sensor import Sensor
            from patchsort.camera.threads import use_threads

            use_threads()
            self._sensor = Sensor(self.config, local_map=self._needs_local_maps)
        return self._sensor

    def percepts(self) -> list[Percept]:
        """Every robot's percept of the current state (``sense()``; rendered once per
        state, frames a step skipped are rendered when asked)."""
        return cast(list[Percept], self.sense().percepts)

    def carrying(self) -> list[int | None]:
        """Carried colour per robot as its camera reports it (the robot's own belief)."""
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

