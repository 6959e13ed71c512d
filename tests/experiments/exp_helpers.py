"""Shared helpers for the experiment tests: a tiny wander experiment (no camera, fast)."""

from __future__ import annotations

from pathlib import Path

from patchsort.experiments.grid import ExperimentSpec
from patchsort.experiments.paper import Preset, paper_spec


def tiny_spec(steps: int = 600, trials: int = 2, robots: tuple[int, ...] = (2, 3)
              ) -> ExperimentSpec:
    return paper_spec(Preset(controllers=("wander",), robots=robots, trials=trials, steps=steps))


def trial_bytes(folder: Path) -> dict[str, bytes]:
    """Every trial file of a store folder by name."""
    return {p.name: p.read_bytes() for p in sorted((folder / "trials").iterdir())}
