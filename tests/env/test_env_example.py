"""The README's training example (examples/train_ppo.py) works.

The default suite runs its SuperSuit vectorisation without torch: the env copied after its
reset, the vector env reset and stepped through an episode end. Where SB3 is installed, a
tiny run checks the run folder (same seed, same curve and weights; a rerun continues the
count), and the slow test runs the default SB3 path (the ``train`` extra, see the
example's docstring), e.g. ``python -m pytest -m slow tests/env/test_env_example.py`` in
that virtualenv.
"""

from __future__ import annotations

import importlib.util
import re
import zipfile
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

pytest.importorskip("pettingzoo")
pytest.importorskip("supersuit")


EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "train_ppo.py"


@pytest.fixture(scope="module")
def example() -> ModuleType:
    spec = importlib.util.spec_from_file_location("train_ppo", EXAMPLE)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture
def keep_torch_threads() -> Iterator[None]:
    """The SB3 path sets torch's thread count: give the rest of the suite its own."""
    torch = pytest.importorskip("torch")
    before = torch.get_num_threads()
    yield
    torch.set_num_threads(before)


def trial_seeds(venv: object) -> list[int]:
    """The trial each copy of a SuperSuit ConcatVecEnv runs."""
    return [v.par_env.unwrapped.trial_seed for v in venv.vec_envs]  # type: ignore[attr-defined]


def test_vector_env_copies_the_reset_env_and_steps_through_an_episode_end(
        example: ModuleType) -> None:
    venv = example.make_vec_env(robots=2, max_cycles=3, copies=2, seed=5)
    assert venv.num_envs == 4 and venv.observation_space.shape == (35,)
    obs, infos = venv.reset(seed=5)
    assert obs.shape == (4, 35) and obs.dtype == np.float32
    assert np.all((obs >= 0) & (obs <= 1)), "the percept is scaled to [0, 1] by its bounds"
    assert len(infos) == 4 and "percept" in infos[0]
    assert trial_seeds(venv) == [5, 6]
    rng = np.random.default_rng(0)
    for step in range(1, 5):
        actions = rng.uniform(-1, 1, (4, 2)).astype(np.float32)
        obs, rewards, terms, truncs, infos = venv.step(actions)
        assert obs.shape == (4, 35) and rewards.shape == (4,) and not terms.any()
        assert truncs.all() == (step == 3)
    # the episode ended at step 3: every copy restarted on a new trial of its own stream
    after = trial_seeds(venv)
    assert after[0] != after[1] and set(after).isdisjoint({5, 6})
    assert [v.par_env.unwrapped.core.steps for v in venv.vec_envs] == [1, 1]


def test_terminal_observation_is_handed_over_at_the_episode_end(example: ModuleType) -> None:
    venv = example.make_vec_env(robots=2, max_cycles=2, copies=1, seed=1)
    venv.reset(seed=1)
    venv.step(np.zeros((2, 2), np.float32))
    obs, _, _, truncs, infos = venv.step(np.zeros((2, 2), np.float32))
    assert truncs.all() and all(i["terminal_observation"].shape == (35,) for i in infos)


def test_vectorising_leaves_the_original_env_alone(example: ModuleType) -> None:
    import supersuit as ss

    env = example.make_env(robots=2, max_cycles=5)
    env.reset(seed=2)
    venv = ss.concat_vec_envs_v1(ss.pettingzoo_env_to_vec_env_v1(env), 2, num_cpus=1,
                                 base_class="gymnasium")
    venv.reset(seed=8)
    venv.step(np.zeros((4, 2), np.float32))
    assert env.unwrapped.trial_seed == 2 and env.unwrapped.core.steps == 0


def test_random_mode_runs_the_pipeline_without_torch(example: ModuleType,
                                                     capsys: pytest.CaptureFixture[str]
                                                     ) -> None:
    argv = ["--random", "--robots", "2", "--max-cycles", "4", "--steps", "5"]
    assert example.main(argv) == 0
    out = capsys.readouterr().out
    assert "random policy, 5 steps of 2 trials x 2 robots: 20 agent-steps" in out
    assert "4 agent episodes ended" in out
    assert re.search(r"random policy drove 2 robots for 4 steps \(trial 1000\) in [\d.]+ s: "
                     r"completion [\d.]+ % -> [\d.]+ %", out)


@pytest.mark.slow
def test_ppo_trains_saves_and_the_policy_drives_the_robots_as_a_controller(
        example: ModuleType, keep_torch_threads: None, tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("stable_baselines3")
    out = tmp_path / "ppo"
    argv = ["--timesteps", "2048", "--out", str(out), "--episode-steps", "30"]
    assert example.main(argv) == 0
    text = capsys.readouterr().out
    # 3 robots x 2 copies x 128 steps a rollout: 2,048 agent-steps take 3 rollouts
    assert "trained 2304 agent-steps in" in text and (out / "model.zip").is_file()
    assert re.search(r"controller sb3:\S+model.zip drove 3 robots for 30 steps \(trial 1000\) "
                     r"in [\d.]+ s: completion [\d.]+ % -> [\d.]+ %", text)


TINY = ["--robots", "2", "--copies", "1", "--max-cycles", "20", "--n-steps", "8",
        "--checkpoint-every", "16", "--episode-steps", "5"]


def learnt(out: Path) -> list[tuple[float, ...]]:
    """A run's curve without its clocks (wall time and fps differ run to run)."""
    from patchsort.env.training import read_curve

    return [(r["agent_steps"], r["episodes"], r["mean_return"], r["mean_completion"])
            for r in read_curve(out / "curve.csv")]


def weights(path: Path) -> bytes:
    with zipfile.ZipFile(path) as z:
        return z.read("policy.pth")


def test_same_seed_same_run_and_a_rerun_continues_the_count(
        example: ModuleType, keep_torch_threads: None, tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    """A tiny run (seconds): needs SB3, skipped without it."""
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO

    a, b = tmp_path / "a", tmp_path / "b"
    assert example.main([*TINY, "--timesteps", "48", "--out", str(a)]) == 0
    assert example.main([*TINY, "--timesteps", "48", "--out", str(b)]) == 0
    assert learnt(a) == learnt(b) and len(learnt(a)) == 3
    assert weights(a / "model.zip") == weights(b / "model.zip")

    assert example.main([*TINY, "--timesteps", "80", "--out", str(a), "--resume"]) == 0
    assert "resuming" in capsys.readouterr().out
    assert [r[0] for r in learnt(a)] == [16, 32, 48, 64, 80]  # on from 48, not from 0
    assert sorted(p.name for p in (a / "checkpoints").iterdir()) == [
        "step_16.zip", "step_32.zip", "step_48.zip", "step_64.zip", "step_80.zip"]
    assert PPO.load(a / "model.zip").num_timesteps == 80

    assert example.main([*TINY, "--timesteps", "80", "--out", str(a), "--seed", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "other settings (seed: 0 there, 1 now)" in err


def test_readme_documents_the_example_command() -> None:
    readme = (EXAMPLE.parents[1] / "README.md").read_text()
    assert "python examples/train_ppo.py" in readme and "patchsort bench --env" in readme
    assert 'pip install -c requirements/lock.txt -e ".[train]"' in readme
