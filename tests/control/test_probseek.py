"""ProbSeek (ProbSeekController.java) on hand-made percepts: draws, timeouts, the cycle."""

from __future__ import annotations

import math

import numpy as np
from baseline_helpers import GREEN, blob_at, config, percept

from patchsort.control.probseek import ProbSeekController, State


def controller(seed: int = 0, **overrides: object) -> ProbSeekController:
    return ProbSeekController(config(**overrides), np.random.default_rng(seed))


def test_a_scan_targets_the_smallest_cluster_with_the_pickup_probability() -> None:
    """Fresh controllers seeing a lone puck and a pair: the first step targets the lone
    puck with probability (1 / (1 + 1))^2 = 0.25 (binomial 4.5-sigma bound), never the pair."""
    n = 1500
    hits = 0
    p = percept(blob_at(20.0, 12.0), blob_at(22.0, -12.0, pucks=2))
    for seed in range(n):
        ctl = controller(seed)
        ctl.act(p)
        if ctl.state is State.PU_TARGET:
            assert ctl.goal is not None and round(ctl.goal.y) == 12
            hits += 1
    sigma = math.sqrt(0.25 * 0.75 / n)
    assert abs(hits / n - 0.25) < 4.5 * sigma


def test_pick_up_times_out_after_twenty_steps() -> None:
    ctl = controller(**{"controller.probseek.k1": -1.0})  # always target
    p = percept(blob_at(20.0, 0.0))
    states = []
    for _ in range(23):
        ctl.act(p)
        states.append(ctl.state)
    # targeted on the first step and 20 more (the code gives up at more than PICK_UP_TIME)
    assert states[:21] == [State.PU_TARGET] * 21
    assert states[21] is State.PU_SCAN


def test_placement_times_out_after_forty_steps() -> None:
    ctl = controller(**{"controller.probseek.k2": -1.0})
    p = percept(blob_at(25.0, 10.0, GREEN, pucks=3), carrying=GREEN)
    states = []
    for _ in range(43):
        ctl.act(p)
        states.append(ctl.state)
    assert states[0] is State.DE_SCAN  # the carried puck is noticed first
    assert states[1:42] == [State.DE_TARGET] * 41
    assert states[42] is State.DE_SCAN


def test_a_target_that_vanishes_is_given_up() -> None:
    ctl = controller(**{"controller.probseek.k1": -1.0})
    ctl.act(percept(blob_at(20.0, 0.0)))
    assert ctl.state is State.PU_TARGET
    ctl.act(percept(blob_at(20.0, 15.0)))  # nothing within 10 cm of the last place
    assert ctl.state is State.PU_SCAN


def test_laden_contact_pushes_backs_up_and_turns_to_the_freer_side() -> None:
    ctl = controller(**{"controller.probseek.k2": -1.0})
    far = percept(blob_at(25.0, 0.0, GREEN, pucks=3), carrying=GREEN)
    ctl.act(far)
    ctl.act(far)
    assert ctl.state is State.DE_TARGET
    touching = percept(blob_at(ctl.view.held_x + 6.5, 0.0, GREEN), carrying=GREEN)
    commands = [ctl.act(touching)]
    assert ctl.state is State.DE_PUSH and ctl.deposits == 1
    states = [ctl.state]
    for _ in range(16):
        commands.append(ctl.act(percept()))  # the puck is left behind: not carrying
        states.append(ctl.state)
    assert states[:7] == [State.DE_PUSH] + [State.DE_BACKUP] * 5 + [State.DE_TURN]
    turns = [s for s in states if s is State.DE_TURN]
    assert 5 <= len(turns) <= 10 and states[len(turns) + 6] is State.PU_SCAN
    assert commands[0] == (1.0, 0.0) and commands[1] == (-1.0, 0.0)
    assert commands[6] == (0.0, 1.0)  # an empty map: the left is as free, so left
