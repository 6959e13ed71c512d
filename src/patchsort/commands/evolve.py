"""``patchsort evolve``: CMA-ES over the ``evolved`` controller's genome, resumable.

``patchsort evolve --out results/evolve`` evolves one genome for every robot
(``patchsort.experiments.evolve``) and writes ``best.json``, which ``--controller
evolved:results/evolve/best.json`` runs in ``run``, ``view``, ``compare`` and the env's
``others=``. Rerunning the same command on the same folder continues from the last
completed generation (a larger ``--generations`` extends a finished run); other settings on
an existing folder are refused.

The default budget, 30 generations x 16 genomes x 3 seeds of 2,000 steps with 3 robots,
is 1,440 trials, 2.88 million control steps. Its run of 2026-12-22 (docs/learning) took 47
minutes on 2 cores never left to it alone: 55-60 s a generation beside a PPO run, 80 s
beside a test suite. Well under the two hours the issue allows.
"""

from __future__ import annotations

import argparse
import fcntl
import math
from pathlib import Path

from tqdm import tqdm

from patchsort.commands.common import base_config
from patchsort.config import ConfigError
from patchsort.experiments.evolve import FITNESS, Evolution, EvolveSettings, Generation, note
from patchsort.experiments.flags import add_run_flags, run_options, whole
from patchsort.outputs import OutputError

HELP = ("evolve a neural controller's genome with CMA-ES (one genome for every robot); "
        "writes best.json for --controller evolved:PATH; resumable")

#: defaults (see the module docstring for the budget's arithmetic)
POPULATION, GENERATIONS, SEEDS, STEPS, ROBOTS, HIDDEN, SIGMA0 = 16, 30, 3, 2000, 3, 4, 0.5
#: fields the flags set: --set may not set them behind the flags' back
OWN = {"controller.name": "(evolve's own controller)", "robots.count": "--robots",
       "experiment.steps": "--steps", "experiment.seed": "--seed",
       "controller.evolved.hidden": "--hidden", "controller.evolved.weights": "(the genome)"}


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", required=True, metavar="DIR", help="run folder (resumed)")
    p.add_argument("--config", metavar="FILE", help="base TOML config (default: the paper's)")
    p.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                   help="override a base config field (repeatable)")
    p.add_argument("--generations", metavar="N", help=f"generations to have run when the "
                   f"command ends (default {GENERATIONS}; raise it to extend a run)")
    p.add_argument("--population", metavar="N", help=f"genomes per generation (CMA-ES "
                   f"lambda, 2-1000; default {POPULATION})")
    p.add_argument("--sigma0", metavar="S", help=f"CMA-ES initial step size, > 0 and <= 10 "
                   f"(default {SIGMA0})")
    p.add_argument("--seeds", metavar="N", help=f"training seeds per genome (default {SEEDS})")
    p.add_argument("--steps", metavar="N", help=f"control steps per trial (default {STEPS})")
    p.add_argument("--robots", metavar="N", help=f"robots per trial (default {ROBOTS})")
    p.add_argument("--hidden", metavar="N", help=f"tanh units of the hidden layer, 0-64 "
                   f"(0: linear; default {HIDDEN})")
    p.add_argument("--fitness", metavar="MEASURE", help="twc: the authors' time-weighted "
                   "completion (default); end: completion at the last step")
    p.add_argument("--seed", metavar="N", help="seed of CMA-ES's samples (experiment.seed; "
                   "default the config's)")
    add_run_flags(p)


def positive_float(text: str | None, flag: str, default: float, high: float) -> float:
    """``text`` as a float in (0, high], or ``default`` if the flag was not given."""
    if text is None:
        return default
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not 0 < value <= high:
        raise ConfigError(f"{flag}: must be a number > 0 and <= {high:g} (got {text!r})")
    return value


def settings_from_args(args: argparse.Namespace) -> EvolveSettings:
    """The run's settings from the flags, every value checked (one line naming the flag)."""
    config = base_config(args, OWN, "in evolve")
    fitness = (args.fitness or "twc").strip()
    if fitness not in FITNESS:
        raise ConfigError(f"--fitness: {fitness!r} is not a fitness measure (choose from "
                          f"{', '.join(FITNESS)})")
    seed = whole(args.seed, "--seed", 0, 2**32 - 1)
    base = config.with_overrides({
        "controller.name": "evolved",
        "controller.evolved.hidden": whole(args.hidden, "--hidden", 0, 64) if
        args.hidden is not None else HIDDEN,
        "robots.count": whole(args.robots, "--robots", 1, 64) or ROBOTS,
        "experiment.steps": whole(args.steps, "--steps", 1, 10_000_000) or STEPS,
        "experiment.seed": config.experiment.seed if seed is None else seed})
    return EvolveSettings(
        base_toml=base.to_toml(),
        population=whole(args.population, "--population", 2, 1000) or POPULATION,
        sigma0=positive_float(args.sigma0, "--sigma0", SIGMA0, 10.0),
        seeds=whole(args.seeds, "--seeds", 1, 1000) or SEEDS,
        seed_base=whole(args.seed_base, "--seed-base", 0, 2**62) or 0,
        fitness=fitness,
        generations=whole(args.generations, "--generations", 1, 100_000) or GENERATIONS)


def run(args: argparse.Namespace) -> int:
    settings = settings_from_args(args)
    options = run_options(args)
    out = Path(args.out)
    evolution = Evolution(out, settings, options)
    evolution.check()  # read-only: nothing is written for a folder that is refused
    out.mkdir(parents=True, exist_ok=True)
    with open(out / ".lock", "a") as lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise OutputError(f"--out: {out} is in use by another patchsort evolve") from None
        gens = _run(evolution, settings, bool(options["progress"]))
    best = max(gens, key=lambda g: g.fitness[g.best])
    print(f"{len(gens)} generations; best fitness {best.fitness[best.best]:.2f} "
          f"({settings.fitness}, generation {best.index}) -> {out / 'best.json'}")
    return 0


def _run(evolution: Evolution, settings: EvolveSettings, progress: bool) -> list[Generation]:
    with tqdm(total=settings.generations, unit="gen", desc="evolve",
              disable=not progress or None) as bar:
        resumed = 0

        def shown(gen: Generation, replayed: bool) -> None:
            nonlocal resumed
            resumed += replayed
            bar.update(1)
            fit = gen.fitness
            bar.set_postfix_str(f"best {max(fit):.2f}, mean {sum(fit) / len(fit):.2f}")

        gens = evolution.run(shown)
    if resumed and progress:
        note(f"resumed: {resumed} of {settings.generations} generations were stored in "
             f"{evolution.out}")
    return gens
