"""Shared test helpers: paper configs with quick, camera-free defaults where a test wants them."""

from __future__ import annotations

import os

import pytest

from patchsort.config import Config

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("MPLBACKEND", "Agg")


def wander_config(**overrides: object) -> Config:
    """The paper's world driven by the camera-free ``wander`` controller."""
    return Config.paper().with_overrides({"controller.name": "wander", **overrides})


@pytest.fixture
def wander() -> Config:
    return wander_config()
