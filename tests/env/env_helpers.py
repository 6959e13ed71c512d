"""Small, fast env configs for the env tests (two robots, an 80 x 60 camera)."""

from __future__ import annotations

from typing import Any

from patchsort.config import Config

LIGHT = {"robots.count": 2, "camera.width": 80, "camera.height": 60,
         "controller.name": "seeker"}


def light_config(**overrides: Any) -> Config:
    return Config.paper().with_overrides({**LIGHT, **overrides})
