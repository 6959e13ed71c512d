"""``patchsort bench --quick`` runs end to end (so it cannot rot); its figures are not judged."""

from __future__ import annotations

import pytest

from patchsort.bench.steps import Figure, floors, format_table
from patchsort.cli import main


def test_bench_quick_prints_the_whole_table(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "--quick"]) == 0
    out = capsys.readouterr().out
    for needle in ("physics only", "full SEEKER trial", "sleeping bodies", "Enki peer",
                   "all threads (PATCHSORT_THREADS=all)", "sleeping off / on",
                   "under load (", "under load / quiet, default threads",
                   "cost per step", "| physics |",
                   "| render |", "| vision |", "| behaviours |", "| metrics |",
                   "full SEEKER / physics-only ceiling", "start-up", "part / floor",
                   "Floors: physics, the engine's own steps"):
        assert needle in out


def test_figures_report_median_and_range() -> None:
    fig = Figure("x", "steps/s", [3.0, 1.0, 2.0])
    assert fig.median == 2.0
    assert "| x | 2.0 | 1.0 - 3.0 | steps/s |" in format_table([fig], {}, [])


def test_bad_bench_flags(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "--repeats", "0"]) == 2
    assert "--repeats" in capsys.readouterr().err


def test_stability_refuses_a_zero_repeats(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "--stability", "--repeats", "0"]) == 2
    assert capsys.readouterr().err.startswith("error: --repeats: not used with --stability")


def test_the_competitors_spin_while_inside_and_are_gone_after() -> None:
    import psutil

    from patchsort.bench.steps import competitors

    me = psutil.Process()
    before = {c.pid for c in me.children()}  # earlier tests' helpers (a pool's tracker)
    with competitors(2) as n:
        spinning = [c for c in me.children() if c.is_running() and c.pid not in before]
        assert n == 2 and len(spinning) == 2
        assert all(c.cpu_percent(interval=0.2) > 20 for c in spinning)
    assert not any(c.is_running() and c.status() != psutil.STATUS_ZOMBIE for c in spinning)


def test_floors_time_the_engine_steps_of_the_trial_and_a_pass_over_its_frames() -> None:
    from patchsort.config import Config
    from patchsort.simulation import Simulation

    config = Config.paper()
    rate, got = floors(config, 30, seed=2)
    assert rate > 0 and set(got) == {"physics", "render", "vision"}
    assert all(v > 0 for v in got.values())
    # the timed engine steps are the trial's own: the same trial as one stepped plainly
    plain = Simulation(config, seed=2)
    plain.step(50)
    timed = Simulation(config, seed=2)
    world = timed.world
    world.step = lambda: world.step_engine_timed()  # type: ignore[method-assign, attr-defined]
    timed.step(50)
    assert timed.log == plain.log and timed.behaviours() == plain.behaviours()


def test_the_split_shows_each_floor_and_the_part_over_it() -> None:
    split = {"physics": Figure("physics", "us/step", [300.0]),
             "rest": Figure("rest", "us/step", [50.0])}
    floor = {"physics": Figure("physics floor", "us/step", [200.0])}
    table = format_table([], split, [], floor)
    assert "| physics | 300.0 | 300.0 - 300.0 | us/step | 86 % | 200.0 | 1.5x |" in table
    assert "| rest | 50.0 | 50.0 - 50.0 | us/step | 14 % | | |" in table
