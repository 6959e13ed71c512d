"""One trial of an experiment as a pure function: ``run_trial(config, seed) -> TrialResult``.

The trial does no I/O and returns plain, picklable data, so the same call runs in this
process, in a process pool or on a Dask worker and gives the same result: all randomness
comes from the seed (the ``Simulation`` derives every generator from it). The runner
(``patchsort.experiments.sweep``) and the store own everything that touches the disk.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass
from typing import Any

from patchsort.config import Config
from patchsort.experiments.damage import DamageTracker, KindTally, tally
from patchsort.metrics import metric_row, sorting_metrics
from patchsort.simulation import Simulation

#: called as ``progress(steps_done, steps_total)`` while a trial runs
Progress = Callable[[int, int], None]

#: control steps between progress reports (and the chunk the simulation is stepped by)
PROGRESS_EVERY = 500


@dataclass(frozen=True)
class PuckSnapshot:
    """The pucks at one step: positions (cm), colour indices, and that layout's metrics row
    (the columns of ``TrialResult.columns`` after ``step``)."""

    step: int
    puck_xy: tuple[tuple[float, float], ...]
    puck_colour: tuple[int, ...]
    metrics: tuple[float, ...]

    def to_dict(self) -> dict[str, Any]:
        return {"step": self.step, "puck_xy": [list(p) for p in self.puck_xy],
                "puck_colour": list(self.puck_colour), "metrics": list(self.metrics)}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> PuckSnapshot:
        return cls(step=int(data["step"]),
                   puck_xy=tuple((float(x), float(y)) for x, y in data["puck_xy"]),
                   puck_colour=tuple(int(c) for c in data["puck_colour"]),
                   metrics=tuple(float(v) for v in data["metrics"]))


@dataclass(frozen=True)
class TrialResult:
    """Everything one trial produced.

    Attributes:
        seed: the trial seed.
        config_toml: the resolved config (with ``experiment.seed = seed``): repeats the trial.
        colours: puck colour names, index = colour code in the layouts.
        columns: metric column names, ``step`` first (``Simulation.metrics_columns``).
        rows: the metrics time series, one row per ``metrics.log_every`` steps from step 0.
        layouts: the pucks at step 0, at half-time (``steps // 2``) and at the end.
        damage: per behaviour episode kind, the episodes and the cluster pucks they took
            (``damage.tally``), when the trial was asked to tally them; else None (and
            then absent from ``to_dict``, so other trials' files are as they were).
    """

    seed: int
    config_toml: str
    colours: tuple[str, ...]
    columns: tuple[str, ...]
    rows: tuple[tuple[float, ...], ...]
    layouts: tuple[PuckSnapshot, ...]
    damage: Mapping[str, KindTally] | None = None

    @property
    def steps(self) -> int:
        return self.layouts[-1].step

    def to_dict(self) -> dict[str, Any]:
        data: dict[str, Any] = {
            "seed": self.seed, "config_toml": self.config_toml,
            "colours": list(self.colours), "columns": list(self.columns),
            "rows": [list(r) for r in self.rows],
            "layouts": [lay.to_dict() for lay in self.layouts]}
        if self.damage is not None:
            data["damage"] = {kind: asdict(t) for kind, t in self.damage.items()}
        return data

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TrialResult:
        damage = data.get("damage")
        return cls(seed=int(data["seed"]), config_toml=str(data["config_toml"]),
                   colours=tuple(data["colours"]), columns=tuple(data["columns"]),
                   rows=tuple(tuple(float(v) for v in r) for r in data["rows"]),
                   layouts=tuple(PuckSnapshot.from_dict(d) for d in data["layouts"]),
                   damage=None if damage is None else {
                       str(kind): KindTally(**{k: int(v) for k, v in t.items()})
                       for kind, t in damage.items()})


def _layout(sim: Simulation) -> PuckSnapshot:
    st = sim.state()
    m = sorting_metrics(st.puck_xy, st.puck_colour, sim.config)
    return PuckSnapshot(step=st.step,
                        puck_xy=tuple((float(x), float(y)) for x, y in st.puck_xy),
                        puck_colour=tuple(int(c) for c in st.puck_colour),
                        metrics=tuple(float(v) for v in metric_row(m)))


def stops(steps: int, every: int = PROGRESS_EVERY) -> list[int]:
    """Steps at which the trial pauses: every ``every`` steps, half-time and the end."""
    return sorted({*range(every, steps, every), steps // 2, steps} - {0}) if steps else []


def run_trial(config: Config, seed: int, progress: Progress | None = None,
              damage: bool = False) -> TrialResult:
    """Run one seeded trial for ``config.experiment.steps`` control steps.

    Args:
        config: the trial's configuration; ``experiment.seed`` is set to ``seed`` in the
            stored config so that it repeats the trial on its own.
        seed: the trial seed (drives placement and every behaviour's random draws).
        progress: optional ``progress(done, total)``, called every few hundred steps.
        damage: also tally the behaviour episodes and the cluster pucks they took
            (``damage.DamageTracker``: it only reads the states, so the trial is the same).
    """
    config = config.with_overrides({"experiment.seed": int(seed)})
    steps = config.experiment.steps
    sim = Simulation(config, seed)
    tracker = DamageTracker(sim) if damage else None
    if tracker is not None:
        sim.observers.append(tracker.observe)
    layouts = [_layout(sim)]
    done = 0
    for stop in stops(steps):
        sim.step(stop - done)
        done = stop
        if stop == steps // 2 and stop != steps:
            layouts.append(_layout(sim))
        if progress is not None:
            progress(done, steps)
    if steps // 2 == 0 and steps:
        layouts.append(layouts[0])  # half-time of a 1-step trial is step 0
    if steps:
        layouts.append(_layout(sim))
    else:
        layouts = layouts * 3
    return TrialResult(seed=int(seed), config_toml=config.to_toml(),
                       colours=tuple(config.pucks.colours),
                       columns=tuple(sim.metrics_columns()),
                       rows=tuple(tuple(float(v) for v in r) for r in sim.log),
                       layouts=tuple(layouts),
                       damage=None if tracker is None else tally(tracker.finish()))
