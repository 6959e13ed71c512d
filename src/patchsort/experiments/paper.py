"""The paper's experiment (section IV) as an ``ExperimentSpec``, and a quick preset.

Paper: PROXIMAL and SEEKER; 2, 3, 4 and 5 robots; 3 colours x 10 pucks (the config's
defaults); 60,000 control steps; 5 trials per cell, a different seed per trial. Seeds are
``seed_base .. seed_base + trials - 1`` and the same in every cell.
"""

from __future__ import annotations

from dataclasses import dataclass

from patchsort.config import Config
from patchsort.experiments.grid import Axis, ExperimentSpec


@dataclass(frozen=True)
class Preset:
    """The paper-shaped experiment's knobs."""

    controllers: tuple[str, ...]
    robots: tuple[int, ...]
    trials: int
    steps: int
    seed_base: int = 0


#: the paper's experiment
PAPER = Preset(controllers=("proximal", "seeker"), robots=(2, 3, 4, 5), trials=5, steps=60_000)

#: a first look in about 75 seconds on 2 cores: every robot count, 2 trials, a short run
QUICK = Preset(controllers=("proximal", "seeker"), robots=(2, 3, 4, 5), trials=2, steps=4_000)


def paper_spec(preset: Preset, base: Config | None = None) -> ExperimentSpec:
    """The experiment of ``preset``: a grid over controller and robot count.

    Args:
        preset: controllers, robot counts, trials, steps and first seed.
        base: the config every cell starts from (default: the paper's, ``Config.paper()``).
    """
    config = (base or Config.paper()).with_overrides({"experiment.steps": preset.steps})
    axes = (Axis("controller.name", tuple(preset.controllers)),
            Axis("robots.count", tuple(preset.robots)))
    return ExperimentSpec(base_toml=config.to_toml(), axes=axes, trials=preset.trials,
                          seed_base=preset.seed_base)
