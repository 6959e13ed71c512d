"""examples/train_ppo.py on a tiny run (needs the train extra; skipped without SB3): the same
seed trains the same curve and model, a rerun with more timesteps continues from the last
checkpoint without resetting SB3's count, other settings exit 2 with one line."""

from __future__ import annotations

import importlib.util
import zipfile
from pathlib import Path
from types import ModuleType

import pytest

from patchsort.env.training import read_curve

ROOT = Path(__file__).resolve().parents[2]
TINY = ["--robots", "2", "--copies", "1", "--max-cycles", "20", "--n-steps", "8",
        "--checkpoint-every", "16", "--episode-steps", "5"]


def example() -> ModuleType:
    pytest.importorskip("stable_baselines3")
    spec = importlib.util.spec_from_file_location("train_ppo", ROOT / "examples/train_ppo.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def learnt(out: Path) -> list[tuple[float, ...]]:
    """The curve without its clocks (wall time and fps differ run to run)."""
    return [(r["agent_steps"], r["episodes"], r["mean_return"], r["mean_completion"])
            for r in read_curve(out / "curve.csv")]


def weights(path: Path) -> bytes:
    with zipfile.ZipFile(path) as z:
        return z.read("policy.pth")


def test_same_seed_same_run_and_a_rerun_continues_the_count(tmp_path: Path,
                                                           capsys: pytest.CaptureFixture[str]
                                                           ) -> None:
    train_ppo = example()
    a, b = tmp_path / "a", tmp_path / "b"
    assert train_ppo.main([*TINY, "--timesteps", "48", "--out", str(a)]) == 0
    assert train_ppo.main([*TINY, "--timesteps", "48", "--out", str(b)]) == 0
    assert learnt(a) == learnt(b) and len(learnt(a)) == 3
    assert weights(a / "model.zip") == weights(b / "model.zip")

    assert train_ppo.main([*TINY, "--timesteps", "80", "--out", str(a), "--resume"]) == 0
    assert "resuming" in capsys.readouterr().out
    steps = [r[0] for r in learnt(a)]
    assert steps == [16, 32, 48, 64, 80]  # continued at 48, not restarted at 0
    assert sorted(p.name for p in (a / "checkpoints").iterdir()) == [
        "step_16.zip", "step_32.zip", "step_48.zip", "step_64.zip", "step_80.zip"]
    from stable_baselines3 import PPO

    assert PPO.load(a / "model.zip").num_timesteps == 80

    assert train_ppo.main([*TINY, "--timesteps", "80", "--out", str(a), "--seed", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "other settings (seed: 0 there, 1 now)" in err
