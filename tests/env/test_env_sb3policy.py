"""A saved SB3 PPO policy as the controller ``sb3:PATH``: the same commands as the policy
driving the env's agents, in ``Simulation``, the single-agent env's ``others=`` and
``patchsort run``; one-line errors for a missing file, a file that is no PPO zip and a
missing ``train`` extra. The policy is a freshly initialised tiny one: nothing is trained."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pettingzoo")

from patchsort.cli import main  # noqa: E402
from patchsort.config import ConfigError  # noqa: E402
from patchsort.control.registry import controller_factory, controller_names  # noqa: E402
from patchsort.simulation import Simulation  # noqa: E402
from tests.env.env_helpers import LIGHT, light_config  # noqa: E402


@pytest.fixture(scope="module")
def saved_policy(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """A tiny PPO, untrained, on the percept observation scaled as train_ppo.py scales it
    (torch's thread count restored after the module: the controller sets it to 1)."""
    pytest.importorskip("stable_baselines3")
    import supersuit as ss
    import torch
    from stable_baselines3 import PPO

    from patchsort.env import parallel_env

    threads = torch.get_num_threads()
    env = ss.normalize_obs_v0(parallel_env(config=light_config(), max_cycles=10))
    env.reset(seed=0)
    venv = ss.concat_vec_envs_v1(ss.pettingzoo_env_to_vec_env_v1(env), 1, num_cpus=1,
                                 base_class="stable_baselines3")
    torch.manual_seed(1)  # PPO(seed=) would seed SuperSuit's vector env, which has no seed
    model = PPO("MlpPolicy", venv, n_steps=8, batch_size=8,
                policy_kwargs={"net_arch": [8]})
    path = tmp_path_factory.mktemp("sb3") / "model.zip"
    model.save(path)
    venv.close()
    yield path
    torch.set_num_threads(threads)


def test_the_controller_gives_the_trial_of_the_policy_driving_the_env(saved_policy: Path
                                                                      ) -> None:
    import supersuit as ss
    from stable_baselines3 import PPO

    from patchsort.env import parallel_env

    model = PPO.load(saved_policy, device="cpu")
    env = ss.normalize_obs_v0(parallel_env(config=light_config(), max_cycles=30))
    obs, _ = env.reset(seed=5)
    while env.agents:
        obs, *_ = env.step({a: model.predict(obs[a], deterministic=True)[0] for a in obs})
    want = env.unwrapped.simulation.state()

    sim = Simulation(light_config(**{"controller.name": f"sb3:{saved_policy}"}), seed=5)
    sim.step(30)
    got = sim.state()
    assert np.array_equal(got.robot_xy, want.robot_xy)
    assert np.array_equal(got.puck_xy, want.puck_xy)
    assert not np.array_equal(got.robot_xy, Simulation(light_config(), seed=5).state().robot_xy)
    assert sim.behaviours() == ["sb3", "sb3"]
    assert f"sb3:{saved_policy}" not in controller_names()  # a file, not a registration


def test_others_and_patchsort_run_take_the_policy(saved_policy: Path, tmp_path: Path) -> None:
    import gymnasium

    env = gymnasium.make("patchsort/PatchSort-v0", config=light_config(),
                         others=f"sb3:{saved_policy}", max_cycles=3)
    env.reset(seed=2)
    for _ in range(3):
        env.step(env.action_space.sample())
    sets = [x for k, v in LIGHT.items() if k != "controller.name" for x in ("--set", f"{k}={v}")]
    assert main(["run", *sets, "--controller", f"sb3:{saved_policy}", "--steps", "5",
                 "--quiet", "--out", str(tmp_path / "run")]) == 0


def test_bad_files_and_a_missing_extra_are_one_line_errors(tmp_path: Path,
                                                           monkeypatch: pytest.MonkeyPatch,
                                                           capsys: pytest.CaptureFixture[str]
                                                           ) -> None:
    with pytest.raises(ConfigError, match=r"'sb3:/nowhere/x\.zip': no such file"):
        controller_factory("sb3:/nowhere/x.zip")
    junk = tmp_path / "junk.zip"
    junk.write_text("not a zip")
    if "stable_baselines3" in sys.modules or _importable("stable_baselines3"):
        with pytest.raises(ConfigError, match="is not an SB3 PPO zip"):
            controller_factory(f"sb3:{junk}")
    monkeypatch.setitem(sys.modules, "stable_baselines3", None)  # import fails: no extra
    with pytest.raises(ConfigError, match="needs the train extra"):
        controller_factory(f"sb3:{tmp_path / 'junk'}")  # ".zip" added when missing
    assert main(["run", "--controller", f"sb3:{junk}", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "needs the train extra" in err


def _importable(module: str) -> bool:
    import importlib.util

    return importlib.util.find_spec(module) is not None
