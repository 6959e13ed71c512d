"""The parts of ``patchsort bench`` (``--env``, ``--camera``, ``--localmap``, ``--video``) run
end to end on their quick plans and print their tables with the in-run references (so they
cannot rot); their figures are not judged. The part flags exclude one another, and flags a
part does not use are refused in one line."""

from __future__ import annotations

import pytest

from patchsort.bench.timing import median_cpu_time
from patchsort.cli import main


@pytest.mark.parametrize(("part", "needles"), [
    ("camera", ("physics step (`PhysicsWorld.step`", "| 80 x 60 | 30 |", "| 160 x 120 | 300 |",
                "x physics step")),
    ("localmap", ("| vision | ", "| map kernel | ", "| vision with maps | ", "| VFH+ | ",
                  "| 1.00x |")),
    ("env", ("| Simulation.step |", "| env, obs=percept |", "cost over Simulation.step",
             "PettingZoo performance_benchmark", "| SyncVectorEnv, 1 envs |")),
    ("video", ("| `run`, no video |", "| `run --video --every 10` |", "with / without video",
               "compose one frame", "uncapped, median frame", "capped at 30 fps: achieved")),
])
def test_a_part_prints_its_table(part: str, needles: tuple[str, ...],
                                 capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", f"--{part}", "--quick", "--repeats", "1"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"patchsort bench --{part} (quick; 1 repetitions")
    for needle in needles:
        assert needle in out, needle


@pytest.mark.parametrize(("argv", "message"), [
    (["--camera", "--localmap"], "not allowed with argument"),
    (["--env", "--stability"], "not allowed with argument"),
    (["--camera", "--steps", "10"], "--steps: not used with --camera"),
    (["--localmap", "--repeats", "0"], "--repeats: must be at least 1"),
    (["--env", "--seeds", "3"], "--seeds: only with --stability"),
])
def test_bad_part_flags(argv: list[str], message: str,
                        capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", *argv]) == 2
    assert message in capsys.readouterr().err


def test_video_without_the_viz_extra_names_it(monkeypatch: pytest.MonkeyPatch,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    import importlib.util

    found = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "pygame" else found(name, *a))
    assert main(["bench", "--video", "--quick"]) == 2
    assert "--video: needs the viz extra (pygame is missing)" in capsys.readouterr().err


def test_median_cpu_time_warms_up_then_times_every_call() -> None:
    calls: list[int] = []
    seconds = median_cpu_time(lambda: calls.append(1), calls=4, repeats=3)
    assert len(calls) == 1 + 4 * 3 and seconds >= 0.0
