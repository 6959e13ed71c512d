"""Speed of the environment, side by side with the simulation it wraps (``patchsort bench
--env``).

Every figure is the median of several repetitions, the repetitions of all figures
interleaved so that a busy machine slows them alike. The step rates of one process are
per second of this process's CPU time (all its threads), which other processes on a
shared machine disturb far less than wall time; the vector envs' rates are per wall second
(their workers are other processes):

- ``Simulation.step`` of SEEKER on the paper's world (its frames skipped while a robot
  replays a blind cycle), and the same loop of public phases rendering every robot every
  step (``advance(decide(sense()))``), which is what an environment must do: a policy may
  read any frame;
- the ParallelEnv driven by ``ControllerPolicy("seeker")`` (the same trial, bit for bit)
  with ``obs="percept"`` and with ``obs="rgb"``;
- PettingZoo's own ``performance_benchmark`` (AEC form, random actions, 5 s);
- env-steps per second of Gymnasium vector envs of the single-agent env, for 1, 8 and 32
  copies: ``SyncVectorEnv`` (one process) and ``AsyncVectorEnv`` (one spawned process per
  copy; forked ones die, see ``vector_rate``).

Speed is reported, never asserted.
"""

from __future__ import annotations

import contextlib
import io
import re
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from patchsort.bench.steps import Figure
from patchsort.config import Config
from patchsort.simulation import Simulation

#: warm-up steps before any timing (kernels compiled, caches filled)
WARMUP = 10


@dataclass
class EnvPlan:
    """How much to measure."""

    steps: int = 300
    repeats: int = 5
    vector_sizes: tuple[int, ...] = (1, 8, 32)
    vector_steps: int = 40
    asynchronous: bool = True
    pz_seconds: bool = True

    @classmethod
    def quick(cls) -> EnvPlan:
        return cls(steps=100, repeats=3, vector_sizes=(1, 8), vector_steps=15,
                   asynchronous=False)


def bench_config() -> Config:
    """SEEKER, 3 robots, the paper's world and camera."""
    return Config.paper().with_overrides({"controller.name": "seeker", "robots.count": 3})


def sim_rate(config: Config, steps: int, every_frame: bool, seed: int = 1) -> float:
    """Control steps per second of ``Simulation.step``, or of the phases rendering every
    robot's frame every step."""
    sim = Simulation(config, seed)
    sim.step(WARMUP)
    t0 = time.process_time()
    if every_frame:
        for _ in range(steps):
            sim.advance(sim.decide(sim.sense()))
    else:
        sim.step(steps)
    return steps / (time.process_time() - t0)


def env_rate(config: Config, steps: int, obs: str, seed: int = 1) -> float:
    """Steps per second of the ParallelEnv driven by ``ControllerPolicy``."""
    from patchsort.env import ControllerPolicy, parallel_env

    env = parallel_env(config=config, obs=obs, max_cycles=WARMUP + steps)
    o, infos = env.reset(seed=seed)
    policy = ControllerPolicy(config.controller.name).reset(env)
    for _ in range(WARMUP):
        o, _, _, _, infos = env.step(policy.actions(o, infos))
    t0 = time.process_time()
    for _ in range(steps):
        o, _, _, _, infos = env.step(policy.actions(o, infos))
    return steps / (time.process_time() - t0)


def pettingzoo_benchmark(config: Config) -> tuple[float, float]:
    """(turns/s, cycles/s) printed by ``pettingzoo.test.performance_benchmark``."""
    from pettingzoo.test import performance_benchmark

    from patchsort.env import env

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        performance_benchmark(env(config=config, max_cycles=10_000))
    found = dict((unit, float(v)) for v, unit in
                 re.findall(r"([0-9.eE+-]+) (turns|cycles) per second", out.getvalue()))
    return found["turns"], found["cycles"]


def vector_rate(config: Config, n: int, steps: int, asynchronous: bool) -> float:
    """Env-steps per second (steps x copies) of a vector env of the single-agent env."""
    import gymnasium

    from patchsort.env import ENV_ID

    def make() -> Callable[[], Any]:
        # the module prefix imports patchsort.env (which registers the id) in a fresh worker
        return lambda: gymnasium.make(f"patchsort.env:{ENV_ID}", config=config,
                                      max_cycles=100_000)

    fns = [make() for _ in range(n)]
    # spawned, not forked: a fork of a process whose numba kernels started OpenMP threads
    # is killed by libgomp ("fork() called from a process already using GNU OpenMP")
    venv = (gymnasium.vector.AsyncVectorEnv(fns, context="spawn") if asynchronous
            else gymnasium.vector.SyncVectorEnv(fns))
    try:
        venv.reset(seed=0)
        rng = np.random.default_rng(0)
        for _ in range(3):
            venv.step(rng.uniform(-1, 1, (n, 2)).astype(np.float32))
        t0 = time.perf_counter()
        for _ in range(steps):
            venv.step(rng.uniform(-1, 1, (n, 2)).astype(np.float32))
        return n * steps / (time.perf_counter() - t0)
    finally:
        venv.close()


def run_env_bench(plan: EnvPlan, progress: Callable[[str], None] = lambda s: None
                  ) -> list[str]:
    """Measure everything of the plan; the lines of the report (a markdown table)."""
    config = bench_config()
    names = ("Simulation.step", "phases, every frame rendered", "env, obs=percept",
             "env, obs=rgb")
    rates = {k: Figure(k, "steps per CPU-s") for k in names}
    progress("env step against Simulation.step")
    for _ in range(plan.repeats):  # interleaved: a busy machine slows all alike
        rates["Simulation.step"].values.append(sim_rate(config, plan.steps, False))
        rates["phases, every frame rendered"].values.append(
            sim_rate(config, plan.steps, True))
        rates["env, obs=percept"].values.append(env_rate(config, plan.steps, "percept"))
        rates["env, obs=rgb"].values.append(env_rate(config, plan.steps, "rgb"))
    lines = ["| figure | median | range | unit |", "|---|---|---|---|"]
    lines += [r.row() for r in rates.values()]
    sim, every = rates["Simulation.step"].median, rates["phases, every frame rendered"].median
    for name in ("env, obs=percept", "env, obs=rgb"):
        env = rates[name].median
        lines.append(f"| {name}: cost over Simulation.step | {100 * (sim / env - 1):+.1f} % "
                     f"| | CPU time per step |")
        lines.append(f"| {name}: cost over every-frame phases | "
                     f"{100 * (every / env - 1):+.1f} % | | CPU time per step |")
    if plan.pz_seconds:
        progress("pettingzoo performance_benchmark")
        turns, cycles = pettingzoo_benchmark(config)
        lines.append(f"| PettingZoo performance_benchmark (AEC, random actions) | "
                     f"{turns:,.1f} turns/s, {cycles:,.1f} cycles/s | | 5 s |")
    kinds = [False, True] if plan.asynchronous else [False]
    for asynchronous in kinds:
        for n in plan.vector_sizes:
            kind = "AsyncVectorEnv" if asynchronous else "SyncVectorEnv"
            progress(f"{kind} of {n}")
            r = Figure(f"{kind}, {n} envs", "env-steps/s")
            try:
                for _ in range(max(1, plan.repeats // 2)):
                    r.values.append(vector_rate(config, n, plan.vector_steps, asynchronous))
            except (OSError, EOFError, RuntimeError) as err:  # a worker died: say so
                lines.append(f"| {r.name} | failed: {type(err).__name__} | | |")
                continue
            lines.append(r.row())
    return lines
