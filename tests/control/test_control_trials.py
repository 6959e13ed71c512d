"""Whole trials through the camera: carried colour vs physics, outputs at step 0, SEEKER."""

from __future__ import annotations

import json
import statistics
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pytest

from patchsort.config import Config
from patchsort.simulation import Simulation

HELD = 6.25 + 3.2  # a puck centred this far ahead of the robot centre sits in its scoop


def test_camera_carried_colour_agrees_with_physics_over_a_long_run() -> None:
    cfg = Config.paper().with_overrides({"controller.name": "seeker", "robots.count": 3})
    sim = Simulation(cfg, seed=3)
    agree = total = carried = 0
    for _ in range(1500):
        cam, truth = sim.carrying(), sim.carrying_truth()
        agree += sum(a == b for a, b in zip(cam, truth, strict=True))
        carried += sum(t is not None for t in truth)
        total += len(cam)
        sim.step()
    assert carried > 0.1 * total, "the robots should carry pucks for part of the run"
    # a held puck is where the physics' holds() says; the camera samples the gripper centre
    assert agree / total >= 0.99, agree / total


def test_behaviours_named_and_all_exercised_in_a_seeker_trial() -> None:
    cfg = Config.paper().with_overrides({"controller.name": "seeker", "robots.count": 3})
    sim = Simulation(cfg, seed=4)
    seen: set[str] = set()
    for _ in range(800):
        sim.step()
        seen.update(sim.behaviours())
    assert {"colour_back_up", "steer_away", "colour_seek", "straight"} <= seen


def test_steer_away_turns_away_from_the_wall_on_the_left() -> None:
    # robot near the top rim (y = 55.5), heading east and slightly toward it
    cfg = Config.paper().with_overrides({
        "layout.pucks": [], "layout.robots": [[0.0, 46.0, 30.0]], "robots.count": 1,
        "controller.name": "proximal", "controller.steer_away.big_turn_probability": 0.0})
    sim = Simulation(cfg, seed=0)
    p = sim.percepts()[0]
    assert p.wall_left > p.wall_right
    sim.step()
    assert sim.behaviours()[0] == "steer_away"
    h0 = sim.state().robot_heading[0]
    sim.step(2)
    assert sim.state().robot_heading[0] < h0  # turning right, clockwise


def test_final_state_at_step_0_reports_a_puck_placed_in_the_scoop(tmp_path: Path) -> None:
    from patchsort.cli import main

    cfg = Config.paper().with_overrides({
        "layout.pucks": [[HELD, 0.0, "pink"], [30.0, 20.0, "red"]],
        "layout.robots": [[0.0, 0.0, 0.0]], "robots.count": 1,
        "controller.name": "seeker", "experiment.steps": 0})
    path = tmp_path / "c.toml"
    cfg.save(path)
    assert main(["run", "--config", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    state = json.loads((tmp_path / "out" / "final_state.json").read_text())
    assert state["step"] == 0
    robot = state["robots"][0]
    assert robot["carrying"] == "pink"
    assert robot["behaviour"] == "none"  # nothing has acted yet at step 0
    sim = Simulation(cfg)
    sim.step()
    assert sim.final_state()["robots"][0]["behaviour"] in {"colour_seek", "straight"}


@pytest.mark.parametrize("name", ["seeker", "proximal"])
def test_same_seed_same_trial(name: str) -> None:
    cfg = Config.paper().with_overrides({"controller.name": name, "robots.count": 3})
    runs = []
    for _ in range(2):
        sim = Simulation(cfg, seed=11)
        trace = []
        for _ in range(300):
            sim.step()
            trace.append(sim.behaviours())
        runs.append((json.dumps(sim.final_state()), trace, sim.log))
    assert runs[0] == runs[1]


def _final_completion(args: tuple[str, int, int]) -> float:
    name, seed, steps = args
    cfg = Config.paper().with_overrides({"controller.name": name, "robots.count": 3})
    sim = Simulation(cfg, seed=seed)
    sim.step(steps)
    return sim.log[-1][1]


@pytest.mark.slow
def test_seeker_beats_proximal() -> None:
    """3 robots, 5 seeds, 20,000 steps: SEEKER's mean completion is higher.

    Recorded before the fidelity work (U scoop, tau_match 0.292): SEEKER 34.0 %
    [36.7, 36.7, 30.0, 43.3, 23.3], PROXIMAL 31.3 % [30.0, 30.0, 26.7, 30.0, 40.0]
    (``python -m pytest tests/control -m slow -s``; about 5 minutes on 2 cores then, over
    7 now). After it the 60,000-step reproduction has SEEKER well ahead at 3 robots
    (76.7 % against 50.7 %). Five trials of 20,000 steps are few: the margin is small.
    On the fidelity defaults (2026-12-16): SEEKER 74.0 % [73.3, 66.7, 76.7, 76.7, 76.7],
    PROXIMAL 58.0 % [83.3, 46.7, 50.0, 40.0, 70.0].
    """
    seeds, steps = range(5), 20000
    jobs = [(name, s, steps) for name in ("seeker", "proximal") for s in seeds]
    with ProcessPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(_final_completion, jobs))
    seeker, proximal = results[:5], results[5:]
    print(f"\nSEEKER   {statistics.mean(seeker):.1f} % {seeker}"
          f"\nPROXIMAL {statistics.mean(proximal):.1f} % {proximal}")
    assert statistics.mean(seeker) > statistics.mean(proximal)
