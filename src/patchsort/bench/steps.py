"""Speed figures measured side by side in one run (``patchsort bench``).

Every figure is the median of several repetitions, with the min-max range: the physics-only
ceiling of the paper's world, a full SEEKER trial, the split of its step into physics,
rendering, vision, behaviours, metrics and the rest, the Enki peer (a C++ simulator with
60-pixel line cameras, when Debian's ``python3-enki2`` is present; ``patchsort.bench.peer`` finds
it) and the ratios between them. Scaling with robots and pucks, and the start-up time of
``patchsort run --steps 0``, complete the table. Speed is reported, never asserted.
"""

from __future__ import annotations

import contextlib
import os
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

from patchsort.bench.peer import find_peer, run_peer
from patchsort.camera.threads import THREADS_ENV
from patchsort.config import Config
from patchsort.simulation import SectionClock, Simulation

SECTIONS = ("physics", "render", "vision", "behaviours", "metrics", "snapshot", "rest")
#: the parts of a step with a floor (``floors``), and what the floor is
FLOORS = {"physics": "the engine's own steps, no Python around them",
          "render": "one write per pixel of every frame",
          "vision": "one read per pixel of every frame"}


@dataclass
class Figure:
    """One measured quantity: its repetitions and unit."""

    name: str
    unit: str
    values: list[float] = field(default_factory=list)

    @property
    def median(self) -> float:
        return statistics.median(self.values) if self.values else float("nan")

    def row(self) -> str:
        if not self.values:
            return f"| {self.name} | n/a | | {self.unit} |"
        lo, hi = min(self.values), max(self.values)
        return f"| {self.name} | {self.median:,.1f} | {lo:,.1f} - {hi:,.1f} | {self.unit} |"


def _config(controller: str, robots: int = 3, pucks_per_colour: int = 10,
            width: int = 160) -> Config:
    return Config.paper().with_overrides({
        "controller.name": controller, "robots.count": robots,
        "pucks.per_colour": pucks_per_colour, "camera.width": width,
        "camera.height": width * 3 // 4})


def steps_per_second(config: Config, steps: int, seed: int = 1, warmup: int = 20,
                     clock: SectionClock | None = None) -> float:
    """Control steps per second of a trial (after a short warm-up that compiles kernels)."""
    return _timed_trial(config, steps, seed, warmup, clock)[0]


def _timed_trial(config: Config, steps: int, seed: int, warmup: int,
                 clock: SectionClock | None,
                 prepare: Callable[[Simulation], None] | None = None
                 ) -> tuple[float, Simulation]:
    """``steps_per_second`` and the trial; ``prepare`` is called after the warm-up."""
    sim = Simulation(config, seed=seed)
    sim.step(warmup)
    if prepare is not None:
        prepare(sim)
    if clock is not None:
        clock.restart()
        sim.clock = clock
    t0 = time.perf_counter()
    sim.step(steps)
    return steps / (time.perf_counter() - t0), sim


def physics_steps_per_second(config: Config, steps: int, seed: int = 1) -> float:
    """Control steps per second of the physics alone: the world stepped with fixed drive
    commands (robots driving forward with a slight turn), no cameras, no controllers."""
    sim = Simulation(config.with_overrides({"controller.name": "wander"}), seed=seed)
    world = sim.world
    import numpy as np

    world.set_drive(np.tile([1.0, 0.2], (config.robots.count, 1)))
    sub = config.physics.substeps
    t0 = time.perf_counter()
    for _ in range(steps):
        for _ in range(sub):
            world.step()
        world.snapshot(0)
    return steps / (time.perf_counter() - t0)


def floors(config: Config, steps: int, seed: int = 1, warmup: int = 20,
           clock: SectionClock | None = None) -> tuple[float, dict[str, float]]:
    """A trial of ``config`` (its steps per second, as ``steps_per_second``, split by
    ``clock``) and, in the same steps, each part's floor in us per control step: physics,
    the engine's own steps (``PhysicsWorld.step_engine_timed``: Chipmunk alone, none of the
    Python around it; timing them adds two clock reads per physics step); render, one write
    per pixel of every frame the trial rendered (a copy of the static background); vision,
    one read per pixel of them (their maximum). The same steps, so the host's drift between
    runs cannot put a floor above its part."""
    import numpy as np

    from patchsort.world.physics import PhysicsWorld

    engine: list[float] = []
    skipped: list[int] = []

    def time_the_engine(sim: Simulation) -> None:
        world = sim.world
        if not isinstance(world, PhysicsWorld):
            raise TypeError("floors: the trial's world is not the pymunk world")
        world.step = lambda: engine.append(world.step_engine_timed())  # type: ignore[method-assign]
        skipped.append(sim.frames_skipped)

    rate, sim = _timed_trial(config, steps, seed, warmup, clock, time_the_engine)
    frames = sim.config.robots.count * steps - (sim.frames_skipped - skipped[0])
    base = sim.sensor.tables.base
    scratch = np.empty((max(1, frames), base.shape[0]), dtype=np.uint8)
    scratch.fill(1)  # its pages touched before the timing, as a renderer's buffers are
    t0 = time.perf_counter()
    scratch[:] = base
    t1 = time.perf_counter()
    scratch.max()
    t2 = time.perf_counter()
    return rate, {"physics": sum(engine) / steps * 1e6, "render": (t1 - t0) / steps * 1e6,
                  "vision": (t2 - t1) / steps * 1e6}


def enki_figure(fig: Figure, robots: int, steps: int, repeats: int) -> str | None:
    """Fill ``fig`` with the Enki peer's steps per second; None, or why it was not measured
    (no script, no interpreter with the bindings and the command to install them, a
    failure)."""
    peer = find_peer()
    if isinstance(peer, str):
        return peer
    try:
        for _ in range(repeats):
            fig.values.append(run_peer(peer, robots, steps))
    except (RuntimeError, OSError, subprocess.TimeoutExpired) as err:
        fig.values.clear()
        return str(err)
    return None


def startup_seconds() -> float:
    """Wall time of ``patchsort run --steps 0`` in a new process (kernels cached)."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "patchsort.cli", "run", "--steps", "0", "--quiet",
               "--out", str(Path(tmp) / "r")]
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True)
        return time.perf_counter() - t0


@dataclass
class BenchPlan:
    """How much to measure: ``quick`` for the test suite, the default for RESULTS.md."""

    steps: int = 2000
    repeats: int = 5
    enki_steps: int = 20000
    robot_counts: tuple[int, ...] = (1, 2, 4, 8, 16)
    puck_counts: tuple[int, ...] = (10, 100)  # per colour: 30 and 300 pucks
    scaling_steps: int = 500
    load_steps: int = 1000  # per repetition under load (steps are slower there)

    @classmethod
    def quick(cls) -> BenchPlan:
        return cls(steps=200, repeats=3, enki_steps=3000, robot_counts=(1, 4),
                   puck_counts=(10, 30), scaling_steps=100, load_steps=100)


def _repeat(fig: Figure, repeats: int, fn: Callable[[], float | None]) -> Figure:
    for _ in range(repeats):
        value = fn()
        if value is not None:
            fig.values.append(value)
    return fig


def run_bench(plan: BenchPlan, progress: Callable[[str], None] = lambda s: None
              ) -> tuple[list[Figure], dict[str, Figure], list[str], dict[str, Figure]]:
    """Measure everything; returns the main figures, the step split, the ratio lines and
    the floors of the parts that have one (``floors``)."""
    seeker = _config("seeker")
    progress("physics only")
    phys = _repeat(Figure("physics only (3 robots, 30 pucks; the ceiling)", "steps/s"),
                   plan.repeats, lambda: physics_steps_per_second(seeker, plan.steps))
    paper_step = seeker.with_overrides({"physics.engine_substeps": 1})
    phys1 = _repeat(Figure("physics only, one Chipmunk step per physics step (the paper's)",
                           "steps/s"),
                    plan.repeats, lambda: physics_steps_per_second(paper_step, plan.steps))
    progress("full SEEKER")
    split = {name: Figure(name, "us/step") for name in SECTIONS}
    floor = {name: Figure(f"{name} floor", "us/step") for name in FLOORS}
    full = Figure("full SEEKER trial (3 robots, 160 x 120)", "steps/s")
    for rep in range(plan.repeats):
        clock = SectionClock()
        rate, low = floors(seeker, plan.steps, seed=1 + rep, clock=clock)
        full.values.append(rate)
        for name in SECTIONS:
            split[name].values.append(clock.totals.get(name, 0.0) / plan.steps * 1e6)
        for name, value in low.items():
            floor[name].values.append(value)
    progress("sleeping bodies")
    sleepy = seeker.with_overrides({"physics.sleep_time": 0.5})
    slept = Figure("full SEEKER with sleeping bodies (opt-in; the code never sleeps)",
                   "steps/s")
    for rep in range(plan.repeats):  # the seeds of the full SEEKER figure, for a fair ratio
        slept.values.append(steps_per_second(sleepy, plan.steps, seed=1 + rep))
    progress("Enki peer")
    enki = Figure("Enki peer (3 robots, 60-pixel line cameras)", "steps/s")
    enki_missing = enki_figure(enki, 3, plan.enki_steps, plan.repeats)
    figures = [phys, phys1, full, slept, enki]
    progress("all threads")
    every = _repeat(Figure("full SEEKER, camera kernels on all threads (PATCHSORT_THREADS=all)",
                           "steps/s"), plan.repeats, lambda: _all_threads(seeker, plan.steps))
    figures.append(every)
    progress("under load")
    loaded, loaded_all = under_load_figures(seeker, plan)
    figures += [loaded, loaded_all]
    progress("scaling")
    scaled = [(f"SEEKER, {n} robots", _config("seeker", robots=n)) for n in plan.robot_counts]
    scaled += [(f"SEEKER, {3 * per} pucks", _config("seeker", pucks_per_colour=per))
               for per in plan.puck_counts]
    costs: dict[str, dict[str, float]] = {}
    for name, cfg in scaled:
        fig = Figure(name, "steps/s")
        parts: dict[str, list[float]] = {}
        for _ in range(plan.repeats):
            clock = SectionClock()
            fig.values.append(steps_per_second(cfg, plan.scaling_steps, clock=clock))
            for part, total in clock.totals.items():
                parts.setdefault(part, []).append(total / plan.scaling_steps * 1e6)
        costs[name] = {part: statistics.median(v) for part, v in parts.items()}
        costs[name]["total"] = 1e6 / fig.median
        figures.append(fig)
    progress("start-up")
    figures.append(_repeat(Figure("`patchsort run --steps 0` start-up (cached)", "s"),
                           min(plan.repeats, 3), startup_seconds))
    ratios = [f"full SEEKER / physics-only ceiling: {full.median / phys.median:.2f}",
              f"full SEEKER, sleeping off / on: {full.median / slept.median:.2f}",
              f"full SEEKER, all threads / default (one): {every.median / full.median:.2f}",
              f"under load / quiet, default threads: {loaded.median / full.median:.2f}; "
              f"all threads: {loaded_all.median / every.median:.2f}"]
    if enki.values:
        ratios.append(f"full SEEKER / Enki peer: {full.median / enki.median:.2f}")
    else:
        ratios.append(f"Enki peer: not measured ({enki_missing})")
    ratios += scaling_lines(costs, plan)
    return figures, split, ratios, floor


def _all_threads(config: Config, steps: int) -> float:
    """``steps_per_second`` with the camera kernels on every thread of numba's pool."""
    with _threads_env("all"):
        return steps_per_second(config, steps)


@contextlib.contextmanager
def _threads_env(value: str) -> Iterator[None]:
    """``PATCHSORT_THREADS=value`` for the trials made inside (restored after)."""
    import numba

    before, threads = os.environ.get(THREADS_ENV), numba.get_num_threads()
    os.environ[THREADS_ENV] = value
    try:
        yield
    finally:
        if before is None:
            del os.environ[THREADS_ENV]
        else:
            os.environ[THREADS_ENV] = before
        numba.set_num_threads(threads)


@contextlib.contextmanager
def competitors(n: int | None = None) -> Iterator[int]:
    """``n`` CPU-bound processes (default one per core) running while inside: the busy
    machine a user meets on a laptop doing anything else or on a shared node. Started and
    stopped here; yields how many run."""
    count = len(os.sched_getaffinity(0)) if n is None else n
    # each spins until its parent is gone or ten minutes have passed, so a bench killed by a
    # signal (which skips the ``finally``) leaves no spinner behind
    spin = ("import os, time\nparent, end = os.getppid(), time.monotonic() + 600\n"
            "while os.getppid() == parent and time.monotonic() < end:\n    pass\n")
    procs = [subprocess.Popen([sys.executable, "-c", spin]) for _ in range(count)]
    try:
        time.sleep(0.5)  # let them take their cores
        yield count
    finally:
        for proc in procs:
            proc.kill()
        for proc in procs:
            proc.wait()


def under_load_figures(config: Config, plan: BenchPlan) -> list[Figure]:
    """Full SEEKER on the default thread count and on all threads, with a CPU-bound
    competitor per core."""
    with competitors() as n:
        default = _repeat(Figure(f"full SEEKER under load ({n} busy processes), default "
                                 "threads", "steps/s"), plan.repeats,
                          lambda: steps_per_second(config, plan.load_steps))
        every = _repeat(Figure(f"full SEEKER under load ({n} busy processes), all threads",
                               "steps/s"), plan.repeats,
                        lambda: _all_threads(config, plan.load_steps))
    return [default, every]


def scaling_lines(costs: dict[str, dict[str, float]], plan: BenchPlan) -> list[str]:
    """Growth of the cost per step: robots (first to last count) and pucks, the latter
    also split into camera (render + vision) and physics."""
    lines = []
    r0, r1 = plan.robot_counts[0], plan.robot_counts[-1]
    a, b = costs[f"SEEKER, {r0} robots"], costs[f"SEEKER, {r1} robots"]
    lines.append(f"cost per step, {r0} -> {r1} robots: {b['total'] / a['total']:.1f}x "
                 f"for {r1 / r0:.0f}x robots")
    p0, p1 = 3 * plan.puck_counts[0], 3 * plan.puck_counts[-1]
    a, b = costs[f"SEEKER, {p0} pucks"], costs[f"SEEKER, {p1} pucks"]

    def part(c: dict[str, float], *names: str) -> float:
        return sum(c.get(n, 0.0) for n in names)

    cam0, cam1 = part(a, "render", "vision"), part(b, "render", "vision")
    ph0, ph1 = part(a, "physics"), part(b, "physics")
    lines.append(f"cost per step, {p0} -> {p1} pucks: {b['total'] / a['total']:.1f}x in all "
                 f"({a['total']:,.0f} -> {b['total']:,.0f} us); camera (render + vision) "
                 f"{cam1 / cam0:.1f}x ({cam0:,.0f} -> {cam1:,.0f} us); physics "
                 f"{ph1 / ph0:.1f}x ({ph0:,.0f} -> {ph1:,.0f} us)")
    return lines


def format_table(figures: list[Figure], split: dict[str, Figure], ratios: list[str],
                 floor: dict[str, Figure] | None = None) -> str:
    """The bench table as Markdown; ``floor``: the parts' floors (``floors``), as columns
    of the split and a key below it."""
    floor = floor or {}
    lines = ["| figure | median | min - max | unit |", "|---|---|---|---|"]
    lines += [f.row() for f in figures]
    total = sum(f.median for f in split.values())
    lines += ["", "| part of a SEEKER step | median | min - max | unit | share | floor "
              "| part / floor |", "|---|---|---|---|---|---|---|"]
    for name, f in split.items():
        share = f" {100 * f.median / total:.0f} % |" if total else " |"
        low = floor.get(name)
        extra = (f" {low.median:,.1f} | {f.median / low.median:,.1f}x |"
                 if low is not None and low.values and low.median > 0 else " | |")
        lines.append(f"{f.row()}{share}{extra}")
    if floor:
        lines += ["", "Floors: " + "; ".join(f"{name}, {what}" for name, what in FLOORS.items()
                                             if name in floor) + "."]
    lines += ["", *(f"- {r}" for r in ratios)]
    return "\n".join(lines)
