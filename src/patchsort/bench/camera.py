"""What a robot's frame costs (render + percept) beside the physics step (``patchsort bench
--camera``), by resolution and puck count.

States are snapshots of a running SEEKER trial (``timing.trial_states``). For each state the
time of ``Sensor.sense`` over all robots is the median of repetitions of a few calls; the
figure is the median over states, per robot frame, at 80 x 60, 160 x 120 and 320 x 240 with
30 and 300 pucks, with the worst state, the cost per pixel and the ratio to one physics step
(``PhysicsWorld.step``, one substep of a control step) timed the same way in the same run.
CPU time of this process; the kernels run on ``PATCHSORT_THREADS`` threads (default one).
"""

from __future__ import annotations

import statistics
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

from patchsort.bench.timing import median_cpu_time, trial_states
from patchsort.camera.sensor import Sensor
from patchsort.camera.threads import use_threads
from patchsort.config import Config
from patchsort.simulation import Simulation


@dataclass
class CameraPlan:
    """How much to measure; the default is the one RESULTS.md quotes."""

    robots: int = 4
    states: int = 20
    every: int = 25  # control steps between the states
    repeats: int = 5
    calls: int = 20
    widths: tuple[int, ...] = (80, 160, 320)
    puck_counts: tuple[int, ...] = (30, 300)

    @classmethod
    def quick(cls) -> CameraPlan:
        return cls(states=2, every=10, repeats=3, calls=2, widths=(80, 160))


def camera_config(width: int, pucks: int, robots: int) -> Config:
    """SEEKER on the paper's world, the camera ``width`` wide at the paper's 4:3."""
    return Config.paper().with_overrides({
        "camera.width": width, "camera.height": width * 3 // 4, "robots.count": robots,
        "pucks.per_colour": pucks // 3, "controller.name": "seeker"})


def physics_step_seconds(plan: CameraPlan) -> tuple[float, int]:
    """CPU seconds of one ``PhysicsWorld.step`` (30 pucks), and the steps per control step."""
    sim = Simulation(camera_config(160, 30, plan.robots), seed=1)
    sim.step(plan.every)
    return (median_cpu_time(sim.world.step, 10 * plan.calls, plan.repeats),
            sim.config.physics.substeps)


def frame_seconds(config: Config, plan: CameraPlan) -> tuple[list[float], list[float]]:
    """Per robot frame and state: CPU seconds of ``sense`` (render + percept), of ``render``."""
    sensor = Sensor(config)
    sense: list[float] = []
    render: list[float] = []
    for state in trial_states(config, plan.states, plan.every):
        for out, fn in ((sense, sensor.sense), (render, sensor.render)):
            out.append(median_cpu_time(partial(fn, state), plan.calls, plan.repeats)
                       / plan.robots)
    return sense, render


def run_camera_bench(plan: CameraPlan, progress: Callable[[str], None] = lambda s: None
                     ) -> list[str]:
    """Measure the plan; the report's lines (a sentence and a Markdown table)."""
    threads = use_threads()
    progress("physics step")
    physics, substeps = physics_step_seconds(plan)
    lines = [f"physics step (`PhysicsWorld.step`, {plan.robots} robots, 30 pucks): "
             f"{physics * 1e6:.1f} us of CPU; a control step is {substeps} of them. Frames: "
             f"median over {plan.states} states of a SEEKER trial, per robot frame, "
             f"{threads} thread(s).", "",
             "| resolution | pucks | render + percept | render | worst state | per pixel "
             "| x physics step |", "|---|---|---|---|---|---|---|"]
    for width in plan.widths:
        for pucks in plan.puck_counts:
            progress(f"{width} px wide, {pucks} pucks")
            sense, render = frame_seconds(camera_config(width, pucks, plan.robots), plan)
            per = statistics.median(sense)
            pixels = width * (width * 3 // 4)
            lines.append(f"| {width} x {width * 3 // 4} | {pucks} | {per * 1e6:.1f} us | "
                         f"{statistics.median(render) * 1e6:.1f} us | {max(sense) * 1e6:.1f} us "
                         f"| {per / pixels * 1e9:.2f} ns | {per / physics:.2f} |")
    return lines
