"""The README's training example runs (its random-policy smoke mode: no torch in CI)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

pytest.importorskip("pettingzoo")

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "train_ppo.py"


def test_training_example_runs_with_a_random_policy(capsys: pytest.CaptureFixture[str]
                                                    ) -> None:
    spec = importlib.util.spec_from_file_location("train_ppo", EXAMPLE)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.main(["--random", "--robots", "2", "--steps", "5"]) == 0
    assert "random policy, 5 steps" in capsys.readouterr().out


def test_readme_documents_the_example_command() -> None:
    readme = (EXAMPLE.parents[1] / "README.md").read_text()
    assert "python examples/train_ppo.py" in readme and "patchsort bench --env" in readme
