"""A saved Stable-Baselines3 PPO policy as a controller: ``controller.name = "sb3:PATH"``.

``patchsort run --controller sb3:ppo/model.zip``, ``Config`` overrides, the env's
``others="sb3:..."``: the registry (``control.registry.PREFIXED``) hands the name's path to
``sb3_factory``, which loads the model once per process and builds one ``SB3Controller``
per robot. Each step the controller turns the robot's ``Percept`` into the observation the
policy was trained on, with the env's own code (``PerceptVector``: the vector of
``obs="percept"``, and ``PerceptVector.unit``, the scaling to [0, 1] by its bounds that
``examples/train_ppo.py`` applies through SuperSuit's ``normalize_obs_v0``), and acts on
the policy's deterministic action. The number of blobs the vector keeps is read from the
policy's observation size (2C + 5 + k(C + 3) for C colours).

DESIGN: the module lives in ``env/``, not ``control/``: the observation needs the camera's
calibration (zone sizes, ground ranges and areas), and controllers never import the camera
(tests/test_layering.py); the registry names it by a string, imported only when an
``sb3:`` name is looked up. torch and SB3 (the ``train`` extra) are imported then too: a
missing extra, a missing file or a file that is not an SB3 PPO zip is one ``ConfigError``.
The policy runs on one torch thread, as the simulation runs on one: the same trial gives
the same commands.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from patchsort.camera.cache import camera_for
from patchsort.config import Config, ConfigError
from patchsort.control.base import Command, Controller, ControllerFactory
from patchsort.env.observations import PerceptVector
from patchsort.percept import Percept

PREFIX = "sb3:"


class SB3Controller(Controller):
    """One robot driven by a PPO policy on its percept vector.

    Args:
        model: the loaded SB3 model (``predict``).
        vector: the percept vector of the trial's camera, with the policy's blob count.
        scaled: whether the policy observes the vector scaled to [0, 1] (else as it is).
    """

    def __init__(self, model: Any, vector: PerceptVector, scaled: bool) -> None:
        self.model, self.vector, self.scaled = model, vector, scaled

    @property
    def behaviour(self) -> str:
        return "sb3"

    def act(self, percept: Percept | None) -> Command:
        assert percept is not None, "SB3Controller reads every percept"
        obs = self.vector(percept)
        if self.scaled:
            obs = self.vector.unit(obs)
        action, _ = self.model.predict(obs, deterministic=True)
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(-1), -1.0, 1.0)
        return (float(a[0]), float(a[1]))


@lru_cache(maxsize=8)  # a model is loaded once per process, whatever asks for it
def sb3_factory(path: str) -> ControllerFactory:
    """What builds the controllers of ``"sb3:" + path``: the model loaded once, a
    ``SB3Controller`` per robot.

    Raises:
        ConfigError: the ``train`` extra is missing, the file does not exist or is not an
            SB3 PPO zip, or its spaces are not those of the percept observation.
    """
    name = f"controller.name: {PREFIX + path!r}"
    model = load_ppo(path, name)
    obs_space, act_space = model.observation_space, model.action_space
    if (getattr(obs_space, "shape", None) is None or len(obs_space.shape) != 1
            or getattr(act_space, "shape", None) != (2,)):
        raise ConfigError(f"{name}: the policy observes {obs_space} and acts in {act_space}; "
                          "a controller needs the 'percept' observation and 2 actions")
    size = int(obs_space.shape[0])

    def build(config: Config, rng: np.random.Generator) -> SB3Controller:
        vector = PerceptVector(camera_for(config).calibration,
                               blobs_of(size, len(config.pucks.colours), name), config)
        low, high = np.asarray(obs_space.low), np.asarray(obs_space.high)
        if np.all(low == 0) and np.all(high == 1):
            return SB3Controller(model, vector, scaled=True)
        if np.array_equal(low, vector.space.low) and np.array_equal(high, vector.space.high):
            return SB3Controller(model, vector, scaled=False)
        raise ConfigError(f"{name}: the policy's observation bounds are neither [0, 1] nor "
                          "this config's percept vector's")

    return build


def blobs_of(size: int, colours: int, name: str) -> int:
    """k, the blobs of a percept vector of ``size`` slots for ``colours`` colours."""
    k, rest = divmod(size - (2 * colours + 5), colours + 3)
    if k < 0 or rest:
        raise ConfigError(f"{name}: the policy observes {size} numbers; a percept vector of "
                          f"{colours} colours has {2 * colours + 5} + k x {colours + 3}")
    return k


def load_ppo(path: str, name: str) -> Any:
    """The SB3 PPO model saved at ``path`` (or ``path + ".zip"``), on the CPU, one thread."""
    file = Path(path)
    if not file.is_file() and Path(path + ".zip").is_file():
        file = Path(path + ".zip")
    if not file.is_file():
        raise ConfigError(f"{name}: no such file (a PPO model saved by Stable-Baselines3, "
                          "e.g. examples/train_ppo.py's OUT/model.zip)")
    try:
        import torch
        from stable_baselines3 import PPO
    except ImportError as err:
        raise ConfigError(f"{name}: needs the train extra (pip install -e '.[train]'): "
                          f"{err}") from err
    torch.set_num_threads(1)
    try:
        return PPO.load(file, device="cpu")
    except Exception as err:  # a zip of something else, or no zip: any failure says so
        first = (str(err).splitlines() or [""])[0]
        raise ConfigError(f"{name}: {file} is not an SB3 PPO zip ({type(err).__name__}: "
                          f"{first})") from err
