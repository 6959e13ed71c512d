"""Evolving the ``evolved`` controller's genome with CMA-ES, through the experiment engine.

One genome drives every robot of a trial (``control.evolved``). Each generation, CMA-ES
(the ``cma`` package) asks for ``population`` genomes; each runs one trial per training
seed, all through ``runner.run_experiment`` (serial, the local pool or Dask, resumable,
bit-identical for the same seeds), and CMA-ES is told their fitnesses.

Fitness of a genome: the mean over the training seeds of a completion measure of each
whole trial (``FITNESS``):

- ``twc`` (default): the authors' time-weighted completion (``metrics.
  time_weighted_completion``, as ``computeEnsembleData`` in BOTSlab/PuckSwarm
  src/analysis/Analyze.java: the sum over logged rows of step x completion / 100, over the
  sum of the logged steps), in percent. It rewards sorting early as well as sorting well,
  and, averaging every logged row, is far less noisy than one end value: a cluster broken
  up in the last hundred steps costs a little, not everything;
- ``end``: completion at the last step, in percent (what the paper's figure 5 reports).

The training seeds are ``seed_base .. seed_base + seeds - 1`` in every generation, so the
fitnesses of two generations are comparable and ``best.json`` is the best genome measured.
The search starts at the zero genome (the robots stand still) with step size ``sigma0``.

Determinism. CMA-ES draws its samples from ``cma_generator(seed)``, an explicit generator
of the config seed, passed as cma's ``randn`` option; cma's ``seed`` option would seed
numpy's global generator instead, which no code here may rely on (cma then ignores its seed).
Resuming does not unpickle CMA-ES: it builds the strategy anew and replays every completed
generation (ask, compared bit for bit with the stored genomes, then tell the stored
fitnesses), so a resumed run asks exactly the genomes an uninterrupted one asks, and a
store made with another cma (whose replay differs) is refused rather than continued.

Folder layout (``OUT``)::

    evolve.toml               the run's settings and base config (a rerun must match them;
                              only ``generations`` may change)
    trials/NNNN/              generation NNNN's trials: an experiment store (resumable)
    generations/NNNN.json     generation NNNN: the genomes asked, their fitnesses (per seed
                              and mean), CMA-ES's step size after it was told
    best/NNNN.json            that generation's best genome (a genome file)
    best.json                 the best genome of all generations so far (a genome file)

A generation file is written only once its trials are all stored and CMA-ES was told, so a
killed run resumes at the first generation without one, reusing the trials it stored.
"""

from __future__ import annotations

import hashlib
import json
import math
import sys
import tomllib
from collections.abc import Callable, Iterator
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w

from patchsort._version import __version__
from patchsort.config import Config, ConfigError
from patchsort.control.evolved import EvolvedParams, Genome, genome_length
from patchsort.experiments.generation import GenerationSpec
from patchsort.experiments.runner import run_experiment
from patchsort.experiments.store import Store, flatten
from patchsort.metrics import time_weighted_completion
from patchsort.outputs import OutputError, atomic_write, json_text

FITNESS = ("twc", "end")
SETTINGS = "evolve.toml"
SETTINGS_FORMAT = "patchsort-evolve/1"
GENERATION_FORMAT = "patchsort-evolve-generation/1"
#: the spawn key that separates CMA-ES's stream from the trials' (``SeedSequence(seed)``)
CMA_STREAM = 0xC3A


@dataclass(frozen=True)
class EvolveSettings:
    """One evolution run: what identifies it (all but ``generations``) and its length.

    Attributes:
        base_toml: the trials' config (robots, steps, ``controller.name = "evolved"``,
            ``controller.evolved.hidden``); its ``experiment.seed`` seeds CMA-ES.
        population: genomes per generation (CMA-ES's lambda).
        sigma0: CMA-ES's initial step size (the weights start at 0).
        seeds: training seeds per genome.
        seed_base: the first training seed.
        fitness: one of ``FITNESS``.
        generations: generations to have run when the command ends.
    """

    base_toml: str
    population: int
    sigma0: float
    seeds: int
    seed_base: int
    fitness: str
    generations: int

    @property
    def base(self) -> Config:
        return Config.from_toml(self.base_toml, source=SETTINGS)

    def identity(self) -> dict[str, Any]:
        """What a rerun on the same folder must repeat: everything but ``generations``."""
        return {f.name: getattr(self, f.name) for f in fields(self) if f.name != "generations"}

    def digest(self) -> str:
        """SHA-256 of ``identity`` (the genomes' provenance names the run by it)."""
        return hashlib.sha256(json.dumps(self.identity(), sort_keys=True).encode()).hexdigest()

    def to_toml(self) -> str:
        """The settings file: the run's settings, then the base config as ``[config]``."""
        data: dict[str, Any] = {"format": SETTINGS_FORMAT}
        data.update({f.name: getattr(self, f.name) for f in fields(self)
                     if f.name != "base_toml"})
        data["config"] = tomllib.loads(self.base_toml)
        return tomli_w.dumps(data)

    @classmethod
    def from_toml(cls, text: str) -> EvolveSettings:
        """Settings from a settings file (``ValueError``, ``KeyError``: not one)."""
        data = tomllib.loads(text)
        if data.get("format") != SETTINGS_FORMAT:
            raise ValueError(f"format is not {SETTINGS_FORMAT}")
        base = Config.from_toml(tomli_w.dumps(data["config"]), source=SETTINGS)
        return cls(base_toml=base.to_toml(), **{f.name: data[f.name] for f in fields(cls)
                                                if f.name != "base_toml"})


@dataclass(frozen=True)
class Generation:
    """A completed generation: its genomes, fitnesses and CMA-ES's step size after it."""

    index: int
    genomes: tuple[tuple[float, ...], ...]
    trial_fitness: tuple[tuple[float, ...], ...]
    sigma: float

    @property
    def fitness(self) -> tuple[float, ...]:
        """Per genome, the mean over its training seeds."""
        return tuple(float(np.mean(f)) for f in self.trial_fitness)

    @property
    def best(self) -> int:
        """Index of the fittest genome (the first of equal ones)."""
        return int(np.argmax(self.fitness))

    def to_dict(self) -> dict[str, Any]:
        fit = self.fitness
        return {"format": GENERATION_FORMAT, "generation": self.index,
                "best": self.best, "best_fitness": fit[self.best],
                "mean_fitness": float(np.mean(fit)), "sigma": self.sigma,
                "fitness": list(fit), "trial_fitness": [list(f) for f in self.trial_fitness],
                "genomes": [list(g) for g in self.genomes]}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Generation:
        if data.get("format") != GENERATION_FORMAT:
            raise ValueError(f"not a generation file (format is not {GENERATION_FORMAT})")
        return cls(index=int(data["generation"]),
                   genomes=tuple(tuple(float(v) for v in g) for g in data["genomes"]),
                   trial_fitness=tuple(tuple(float(v) for v in f)
                                       for f in data["trial_fitness"]),
                   sigma=float(data["sigma"]))


class _Randn:
    """cma's ``randn(lam, N)`` option drawn from an explicit generator (picklable)."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def __call__(self, *shape: int) -> np.ndarray:
        return self.rng.standard_normal(shape)


def cma_generator(seed: int) -> np.random.Generator:
    """CMA-ES's own stream of the config seed, apart from every trial's streams."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(CMA_STREAM,)))


def new_strategy(settings: EvolveSettings) -> Any:
    """A fresh ``cma.CMAEvolutionStrategy`` for ``settings`` (silent, writes no files)."""
    import cma

    base = settings.base
    n = genome_length(len(base.pucks.colours), _params(base).hidden)
    opts = {"popsize": settings.population, "randn": _Randn(cma_generator(
        base.experiment.seed)), "seed": math.nan, "verbose": -9, "verb_disp": 0,
        "verb_log": 0, "tolflatfitness": math.inf}
    return cma.CMAEvolutionStrategy(np.zeros(n), settings.sigma0, opts)


def _params(config: Config) -> EvolvedParams:
    return config.controller.plugin_params(EvolvedParams, "evolved")


def trial_fitness(columns: tuple[str, ...], rows: tuple[tuple[float, ...], ...],
                  measure: str) -> float:
    """One trial's fitness by ``measure`` (``FITNESS``), in percent."""
    steps = np.array([r[columns.index("step")] for r in rows])
    completion = np.array([r[columns.index("completion")] for r in rows])
    if measure == "end":
        return float(completion[-1])
    return 100.0 * time_weighted_completion(steps, completion)


def _ask(es: Any) -> tuple[tuple[float, ...], ...]:
    return tuple(tuple(float(v) for v in x) for x in es.ask())


def _tell(es: Any, gen: Generation) -> None:
    # cma minimises; the fitness is a completion to maximise
    es.tell([np.array(g) for g in gen.genomes], [-f for f in gen.fitness])


class Evolution:
    """A run folder ``out`` for ``settings``: checks, resumes and runs generations.

    Args:
        out: the run's folder (created).
        settings: the run.
        run_options: what ``runner.run_experiment`` takes besides spec and folder
            (workers, scheduler, allow_mixed_versions); its progress bar is off.
    """

    def __init__(self, out: Path, settings: EvolveSettings,
                 run_options: dict[str, Any] | None = None) -> None:
        self.out, self.settings = out, settings
        self.run_options = {k: v for k, v in (run_options or {}).items() if k != "progress"}

    def check(self) -> None:
        """Refuse (read-only) a folder that is a file, holds other files or another run."""
        out = self.out
        if out.exists() and not out.is_dir():
            raise OutputError(f"--out: {out} exists and is not a folder")
        path = out / SETTINGS
        if not path.is_file():
            stray = [p.name for p in out.iterdir() if not p.name.startswith(".")] \
                if out.is_dir() else []
            if stray:
                raise OutputError(f"--out: {out} holds other files ({', '.join(stray[:3])}) "
                                  f"and no {SETTINGS}; use an empty or new folder")
            return
        try:
            stored = EvolveSettings.from_toml(path.read_text())
        except (OSError, ValueError, KeyError, TypeError, ConfigError) as err:
            raise OutputError(f"--out: {path}: not an evolve settings file ({err})") from None
        mine, theirs = self.settings.identity(), stored.identity()
        for name in mine:
            if mine[name] == theirs[name]:
                continue
            what = f"{name}: stored {theirs[name]}, now {mine[name]}"
            if name == "base_toml":
                a = flatten(tomllib.loads(theirs[name]))
                b = flatten(tomllib.loads(mine[name]))
                key = next(k for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k))
                what = f"{key}: stored {a.get(key)}, now {b.get(key)}"
            raise OutputError(f"--out: {out} holds another evolve run ({what}); use another "
                              "folder")

    def completed(self) -> Iterator[Generation]:
        """The stored generations 0, 1, ... up to the first missing one."""
        g = 0
        while (path := self._generation_path(g)).is_file():
            try:
                gen = Generation.from_dict(json.loads(path.read_text()))
            except (ValueError, KeyError, TypeError) as err:
                raise OutputError(f"--out: {path}: not a valid generation file ({err}); move "
                                  "it away to rerun that generation") from None
            if gen.index != g:
                raise OutputError(f"--out: {path}: holds generation {gen.index}")
            yield gen
            g += 1

    def run(self, on_generation: Callable[[Generation, bool], None] | None = None
            ) -> list[Generation]:
        """Resume (replaying the stored generations) and run up to ``generations``.

        Args:
            on_generation: called as ``(generation, resumed)`` after each generation,
                replayed ones included.

        Returns:
            Every generation, stored and new.
        """
        self.check()
        self.out.mkdir(parents=True, exist_ok=True)
        atomic_write(self.out / SETTINGS, self.settings.to_toml())
        es = new_strategy(self.settings)
        done: list[Generation] = []
        for gen in self.completed():
            if gen.index >= self.settings.generations:
                break
            if _ask(es) != gen.genomes:
                raise OutputError(f"--out: {self._generation_path(gen.index)}: its genomes "
                                  "are not what CMA-ES asks when the run is replayed "
                                  "(another cma or numpy version?); use another folder")
            _tell(es, gen)
            done.append(gen)
            if on_generation is not None:
                on_generation(gen, True)
        while len(done) < self.settings.generations:
            gen = self._run_generation(len(done), _ask(es))
            _tell(es, gen)
            gen = Generation(gen.index, gen.genomes, gen.trial_fitness, float(es.sigma))
            self._save(gen, done)
            done.append(gen)
            if on_generation is not None:
                on_generation(gen, False)
        return done

    def _run_generation(self, g: int, genomes: tuple[tuple[float, ...], ...]) -> Generation:
        s = self.settings
        spec = GenerationSpec(base_toml=s.base_toml, axes=(), trials=s.seeds,
                              seed_base=s.seed_base, generation=g, genomes=genomes)
        folder = self.out / "trials" / f"{g:04d}"
        run_experiment(spec, folder, progress=False, **self.run_options)
        by_key = {t.key: t.result for t in Store(folder).load()}
        fitness = []
        for k in range(len(genomes)):
            fitness.append(tuple(trial_fitness(r.columns, r.rows, s.fitness) for r in (
                by_key[f"g{g:04d}_c{k:03d}_s{s.seed_base + i}"] for i in range(s.seeds))))
        return Generation(g, genomes, tuple(fitness), math.nan)

    def _save(self, gen: Generation, before: list[Generation]) -> None:
        """The generation's genome files first, its generation file last (the mark of a
        completed generation)."""
        best = self.genome(gen, gen.best)
        best.save(self._best_path(gen.index))
        if all(gen.fitness[gen.best] > b.fitness[b.best] for b in before):
            best.save(self.out / "best.json")
        atomic_write(self._generation_path(gen.index), json_text(gen.to_dict()))

    def genome(self, gen: Generation, k: int) -> Genome:
        """Genome ``k`` of ``gen`` as a genome file's content, with its provenance."""
        base = self.settings.base
        return Genome(len(base.pucks.colours), _params(base).hidden,
                      np.array(gen.genomes[k]),
                      {"generation": gen.index, "genome": k, "fitness": gen.fitness[k],
                       "fitness_measure": self.settings.fitness,
                       "training_seeds": [self.settings.seed_base + i
                                          for i in range(self.settings.seeds)],
                       "robots": base.robots.count, "steps": base.experiment.steps,
                       "settings_sha256": self.settings.digest(),
                       "patchsort": __version__})

    def _generation_path(self, g: int) -> Path:
        return self.out / "generations" / f"{g:04d}.json"

    def _best_path(self, g: int) -> Path:
        return self.out / "best" / f"{g:04d}.json"


def note(line: str) -> None:
    """A line on stderr (progress notes that are not results)."""
    print(line, file=sys.stderr)
