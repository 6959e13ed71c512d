"""What the local map costs per robot frame beside vision, and VFH+ on it (``patchsort bench
--localmap``).

States are snapshots of a running SEEKER trial (``timing.trial_states``). For each state all
robots' frames are rendered once; then, on those frames, each of these is timed (median of
repetitions of a few calls, CPU time of this process):

- vision: ``Sensor.perceive`` of a sensor without maps (the paper's percepts);
- map kernel: ``build_local_maps`` of the same frames (what ``local_map=True`` adds);
- vision with maps: ``perceive`` of a ``Sensor(config, local_map=True)``;
- VFH+: ``vfh_plus`` toward straight ahead on each frame's map (the controllers' side);
- render: ``Sensor.render`` (for scale).

The figures are medians over states, per robot frame, with their ratios to vision measured
in the same run. The kernels run on ``PATCHSORT_THREADS`` threads (default one, as in a sweep
worker: CPU time then counts no spinning of idle pool threads).
"""

from __future__ import annotations

import statistics
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

from patchsort.bench.timing import median_cpu_time, trial_states
from patchsort.camera.occupancy import build_local_maps
from patchsort.camera.sensor import Sensor
from patchsort.camera.threads import use_threads
from patchsort.config import Config
from patchsort.control.vfh import VFHParams, vfh_plus
from patchsort.localmap import LocalMap

#: the figures, in the order of the table; ratios are to "vision"
PARTS = ("render", "vision", "map kernel", "vision with maps", "VFH+")


@dataclass
class LocalMapPlan:
    """How much to measure; the default is the one the README quotes."""

    robots: int = 4
    states: int = 15
    every: int = 200  # control steps between the states
    repeats: int = 5
    calls: int = 20

    @classmethod
    def quick(cls) -> LocalMapPlan:
        return cls(states=2, every=20, repeats=3, calls=2)


def _vfh_all(maps: list[LocalMap], params: VFHParams) -> None:
    for m in maps:
        vfh_plus(m, 0.0, params)


def run_localmap_bench(plan: LocalMapPlan, progress: Callable[[str], None] = lambda s: None
                       ) -> list[str]:
    """Measure the plan; the report's lines (a sentence and a Markdown table)."""
    threads = use_threads()
    config = Config.paper().with_overrides({"robots.count": plan.robots,
                                            "controller.name": "seeker"})
    plain, mapped = Sensor(config), Sensor(config, local_map=True)
    assert mapped.map_tables is not None
    tables, params = mapped.map_tables, VFHParams.from_config(config)
    figures: dict[str, list[float]] = {name: [] for name in PARTS}
    progress(f"{plan.states} states")
    for state in trial_states(config, plan.states, plan.every):
        plain.render(state)
        mapped.render(state)
        labels = plain.labels.copy()
        maps = build_local_maps(labels, tables)
        timed: dict[str, Callable[[], object]] = {
            "render": partial(plain.render, state), "vision": plain.perceive,
            "map kernel": partial(build_local_maps, labels, tables),
            "vision with maps": mapped.perceive, "VFH+": partial(_vfh_all, maps, params)}
        for name, fn in timed.items():
            seconds = median_cpu_time(fn, plan.calls, plan.repeats)
            figures[name].append(1e6 * seconds / state.n_robots)
    med = {name: statistics.median(v) for name, v in figures.items()}
    lines = [f"{plan.robots} robots, {plan.states} states of a SEEKER trial, medians of "
             f"{plan.repeats} x {plan.calls} calls, {threads} thread(s); "
             f"{len(tables.pixel)} mapped pixels, {tables.grid.n_side} x "
             f"{tables.grid.n_forward} cells", "",
             "| per robot frame | median over states | min - max | vs vision |",
             "|---|---|---|---|"]
    lines += [f"| {name} | {med[name]:.1f} us | {min(v):.1f} - {max(v):.1f} us | "
              f"{med[name] / med['vision']:.2f}x |" for name, v in figures.items()]
    return lines
