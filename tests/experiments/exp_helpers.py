"""Shared helpers for the experiment tests: a tiny wander experiment (no camera, fast)."""

from __future__ import annotations

from pathlib import Path

from patchsort.experiments.grid import ExperimentSpec
from patchsort.experiments.paper import Preset, paper_spec
from patchsort.experiments.store import deterministic_text


def tiny_spec(steps: int = 600, trials: int = 2, robots: tuple[int, ...] = (2, 3)
              ) -> ExperimentSpec:
    return paper_spec(Preset(controllers=("wander",), robots=robots, trials=trials, steps=steps))


def trial_bytes(folder: Path) -> dict[str, bytes]:
    """Every trial file of a store folder by name, without its provenance block (wall time,
    versions): the deterministic part that the same seeds give byte for byte."""
    return {p.name: deterministic_text(p.read_text()).encode()
            for p in sorted((folder / "trials").glob("*.json"))}
