"""The keyword arguments every patchsort environment takes, resolved once.

``parallel_env(config=None, *, robots=None, controller=None, overrides=None, obs="percept",
reward="completion_delta", max_cycles=None, render_mode=None, n_blobs=4, state_scale=2.0,
**fields)``: a ``Config`` (or a TOML file's path; default the paper's), then ``--set`` style
overrides, given as ``overrides={"camera.width": 80}``, as ``--set`` strings
(``overrides=["camera.width=80"]``, values parsed as TOML) or as keyword arguments whose
names are dotted fields (``**{"camera.width": 80}``); ``robots`` and ``controller`` are the
shortcuts of ``robots.count`` and ``controller.name``. A bad value raises ``ConfigError``
or ``ValueError`` with one line naming the argument or field and what is allowed.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from patchsort.config import Config, ConfigError, parse_sets
from patchsort.control.registry import check_controller
from patchsort.env.observations import parse_obs
from patchsort.env.rewards import RewardFn

RENDER_MODES = ("rgb_array", "human")


@dataclass(frozen=True)
class EnvOptions:
    """Everything an environment is built from.

    Attributes:
        config: the resolved, validated config.
        obs: observation modes.
        reward: a reward name or callable.
        max_cycles: steps after which every agent is truncated.
        render_mode: None, "rgb_array" or "human".
        n_blobs: blobs in the percept vector.
        state_scale: pixels per cm of the ``state()`` top view.
    """

    config: Config
    obs: tuple[str, ...]
    reward: str | RewardFn
    max_cycles: int
    render_mode: str | None
    n_blobs: int
    state_scale: float


def resolve(config: Config | str | Path | None = None, *, robots: int | None = None,
            controller: str | None = None,
            overrides: Mapping[str, Any] | Sequence[str] | None = None,
            obs: str | Sequence[str] = "percept", reward: str | RewardFn = "completion_delta",
            max_cycles: int | None = None, render_mode: str | None = None, n_blobs: int = 4,
            state_scale: float = 2.0, **fields: Any) -> EnvOptions:
    """The ``EnvOptions`` of these keyword arguments (see the module docstring)."""
    base = (Config.paper() if config is None else
            config if isinstance(config, Config) else Config.load(config))
    if isinstance(overrides, str):
        overrides = [overrides]
    if overrides is not None and not isinstance(overrides, Mapping):
        overrides = parse_sets(list(overrides))
    changes = dict(overrides or {})
    for name, value in fields.items():
        if "." not in name:
            raise TypeError(f"unexpected keyword argument {name!r} (a config field is "
                            f"dotted, e.g. 'camera.width')")
        changes[name] = value
    if robots is not None:
        changes["robots.count"] = robots
    if controller is not None:
        changes["controller.name"] = controller
    cfg = base.with_overrides(changes) if changes else base
    if cfg.robots.count < 1:
        raise ConfigError("robots.count: an environment needs at least one robot (agent)")
    # a registered name, or evolved:PATH / sb3:PATH that loads; else a ConfigError
    check_controller(cfg.controller.name)
    cycles = cfg.experiment.steps if max_cycles is None else int(max_cycles)
    if cycles < 1:
        raise ValueError(f"max_cycles: {max_cycles} must be at least 1")
    if render_mode is not None and render_mode not in RENDER_MODES:
        raise ValueError(f"render_mode: {render_mode!r} is not a render mode (choose from "
                         f"{', '.join(RENDER_MODES)}, or None)")
    if not state_scale > 0:
        raise ValueError(f"state_scale: {state_scale} must be a positive number of px/cm")
    return EnvOptions(cfg, parse_obs(obs), reward, cycles, render_mode, int(n_blobs),
                      float(state_scale))
