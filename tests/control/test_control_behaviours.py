"""Each behaviour against hand-built percepts: triggers, cycles, statistics and sides."""

from __future__ import annotations

import math

import numpy as np
import pytest
from control_helpers import TAU_MATCH, blob, config, percept

from patchsort.control.behaviours import (
    ColourBackUp,
    ColourSeek,
    Escape,
    SteerAway,
    Straight,
    match_thresholds,
    turn_per_step,
)
from patchsort.control.controllers import build_subsumption


def rng(seed: int = 0) -> np.random.Generator:
    return np.random.default_rng(seed)


def binomial_ok(hits: int, n: int, p: float, sigmas: float = 4.5) -> bool:
    return abs(hits - n * p) <= sigmas * math.sqrt(n * p * (1 - p))


# ---- escape -------------------------------------------------------------------------------
@pytest.mark.parametrize("p_r", [0.1, 0.5, 0.9])
def test_escape_triggers_at_rate_k_times_p_r(p_r: float) -> None:
    esc = Escape(config(), rng(1))
    n = 20000
    hits = sum(esc.ready(percept(robot_fraction=p_r)) for _ in range(n))
    assert binomial_ok(hits, n, 0.1 * p_r), (hits, n * 0.1 * p_r)


def test_escape_k_is_configurable() -> None:
    esc = Escape(config(**{"controller.escape.k": 0.5}), rng(2))
    n = 10000
    hits = sum(esc.ready(percept(robot_fraction=0.4)) for _ in range(n))
    assert binomial_ok(hits, n, 0.2)


def test_escape_without_robots_in_view_makes_no_draw() -> None:
    r = rng(3)
    esc = Escape(config(), r)
    before = r.bit_generator.state
    assert not any(esc.ready(percept(robot_fraction=0.0)) for _ in range(100))
    assert r.bit_generator.state == before


def test_escape_holds_one_random_command_for_t_e_steps() -> None:
    cfg = config(**{"controller.escape.k": 1.0})
    ctl = build_subsumption([Escape, SteerAway], cfg, rng(4))
    crowded = percept(robot_fraction=1.0)  # escape is certain
    first = ctl.act(crowded)
    assert ctl.behaviour == "escape"
    commands = [first] + [ctl.act(percept()) for _ in range(59)]
    assert all(c == first for c in commands) and ctl.behaviour == "escape"
    assert -1 <= first[0] <= 1 and -1 <= first[1] <= 1 and first != (0.0, 0.0)
    ctl.act(percept())  # the 61st step: re-arbitrated, nothing ready
    assert ctl.behaviour == "straight"


def test_escape_commands_are_uniform_in_the_full_range() -> None:
    esc = Escape(config(**{"controller.escape.k": 1.0}), rng(5))
    cmds = []
    for _ in range(4000):
        esc.ready(percept(robot_fraction=1.0))
        cmds.append(esc.act(percept()))
    a = np.array(cmds)
    assert a.min() >= -1 and a.max() <= 1
    assert np.allclose(a.mean(axis=0), 0, atol=0.06)
    assert np.allclose(a.std(axis=0), 1 / math.sqrt(3), atol=0.03)


# ---- colour-back-up -----------------------------------------------------------------------
T = TAU_MATCH


@pytest.mark.parametrize(
    ("bz", "carrying", "expected"),
    [
        ((0.0, 0.0, 0.0), None, None),
        ((0.3, 0.3, 0.0), None, None),            # A: heterogeneous
        ((0.6, 0.01, 0.0), 0, None),               # heterogeneous even if one dominates
        ((0.0, T + 0.01, 0.0), 1, "deposit"),      # B: one matching puck
        ((0.0, T - 0.01, 0.0), 1, None),           # too little of the matching colour
        ((T + 0.01, 0.0, 0.0), 1, None),           # C: one non-matching puck
        ((2 * T + 0.01, 0.0, 0.0), 1, "turning"),  # D: two non-matching pucks
        ((2 * T + 0.01, 0.0, 0.0), None, "turning"),  # unladen, two pucks
        ((T + 0.01, 0.0, 0.0), None, None),        # unladen, one puck: drive in, pick it up
        ((0.9, 0.0, 0.0), 0, "deposit"),           # large matching cluster: deposit
    ],
)
def test_colour_back_up_classification(bz, carrying, expected) -> None:
    cbu = ColourBackUp(config(), rng())
    assert cbu.classify(percept(bz, carrying=carrying)) == expected


def test_thresholds_default_to_twice_tau_match() -> None:
    assert match_thresholds(config()) == (T, 2 * T)
    cfg = config(**{"controller.colour_back_up.tau_no_match": 0.7})
    assert match_thresholds(cfg) == (T, 0.7)


def test_colour_back_up_refuses_thresholds_nobody_resolved() -> None:
    """The camera derives tau_match; behaviours do not import it, so one built without the
    camera's facts from a config that does not set it is refused with the way out."""
    from patchsort.config import Config, ConfigError

    paper = Config.paper()
    assert paper.controller.colour_back_up.tau_match is None
    with pytest.raises(ConfigError, match="tau_match: .*controller_facts"):
        ColourBackUp(paper, rng())


def test_colour_back_up_takes_the_cameras_thresholds_unless_the_config_sets_them() -> None:
    """The facts' tau_match and tau_no_match where the config leaves them unset; a tau_match
    the config sets wins, with tau_no_match = 2 * tau_match unless that is set too."""
    from patchsort.config import Config
    from patchsort.percept import SensorFacts

    facts = SensorFacts(tau_match=0.15, tau_no_match=0.3)
    paper = Config.paper()
    assert match_thresholds(paper, facts) == (0.15, 0.3)
    cbu = ColourBackUp(paper, rng(), facts)
    assert (cbu.tau_match, cbu.tau_no_match) == (0.15, 0.3)
    assert T != 0.15 and match_thresholds(config(), facts) == (T, 2 * T)
    no_match = paper.with_overrides({"controller.colour_back_up.tau_no_match": 0.7})
    assert match_thresholds(no_match, facts) == (0.15, 0.7)
    assert match_thresholds(paper, SensorFacts(tau_match=0.6)) == (0.6, 1.0)  # capped at 1


def test_deposit_cycle_forward_back_up_then_turn_away_from_wall() -> None:
    cfg = config()
    ctl = build_subsumption([Escape, ColourBackUp, SteerAway], cfg, rng(6))
    trigger = percept((0.0, 0.5, 0.0), carrying=1)
    commands = [ctl.act(trigger)]
    # wall on the left while backing off: the turn must go right
    walled = percept(wall_left=30, wall_right=2)
    while ctl.behaviour == "colour_back_up" and ctl.layer("colour_back_up").busy:
        commands.append(ctl.act(walled))
    assert commands[:3] == [(1.0, 0.0)] * 3
    assert commands[3:8] == [(-1.0, 0.0)] * 5
    turn = commands[8:]
    p = cfg.controller.colour_back_up
    assert turn and all(c == (p.turn_forward, -p.turn) for c in turn)  # a pure spin, right
    assert ctl.layer("colour_back_up").deposits == 1


def test_turn_angle_is_uniform_between_90_and_270_degrees() -> None:
    cfg = config()
    rate = turn_per_step(cfg)
    assert rate == pytest.approx(1.46 * 3 / 14)
    cbu = ColourBackUp(cfg, rng(7))
    lengths, sides = [], []
    for _ in range(2000):
        assert cbu.ready(percept((0.9, 0.0, 0.0), carrying=None))
        steps = []
        while cbu.busy:
            steps.append(cbu.act(percept()))
        lengths.append(len(steps))
        sides.append(steps[0][1])
    angles = np.degrees(np.array(lengths) * rate)
    assert angles.min() >= 90 - 10 and angles.max() <= 270 + 10
    assert abs(np.median(angles) - 180) < 10
    assert binomial_ok(sum(s > 0 for s in sides), len(sides), 0.5)  # no wall: random side


# ---- steer-away ---------------------------------------------------------------------------
def no_big_turns():
    return config(**{"controller.steer_away.big_turn_probability": 0.0})


@pytest.mark.parametrize(
    ("fields", "side"),
    [
        ({"wall_left": 10, "wall_right": 3}, -1.0),
        ({"wall_left": 0, "wall_right": 5}, 1.0),
        ({"robot_left": 40, "robot_right": 0}, -1.0),
        ({"robot_left": 1, "robot_right": 80}, 1.0),
        # walls take precedence over robots
        ({"wall_left": 0, "wall_right": 4, "robot_left": 90, "robot_right": 0}, 1.0),
    ],
)
def test_steer_away_turns_toward_the_side_with_fewer_obstacle_pixels(fields, side) -> None:
    sa = SteerAway(no_big_turns(), rng(8))
    assert sa.ready(percept(**fields))
    assert sa.act(percept(**fields)) == (0.5, side)


def test_steer_away_not_ready_without_obstacles_and_no_draw() -> None:
    r = rng(9)
    sa = SteerAway(config(), r)
    before = r.bit_generator.state
    assert not sa.ready(percept(robot_fraction=0.5, bz=(0.5, 0.0, 0.0)))
    assert r.bit_generator.state == before


@pytest.mark.parametrize("fields", [
    {"wall_left": 7, "wall_right": 7},
    {"robot_left": 30, "robot_right": 30},
    {"wall_left": 4, "wall_right": 4, "robot_left": 12, "robot_right": 12},
])
def test_steer_away_exact_tie_does_not_trigger_and_makes_no_draw(fields) -> None:
    """An exact tie between a zone's halves gives no side (the code's getTurnSign is 0)."""
    r = rng(14)
    sa = SteerAway(config(), r)
    before = r.bit_generator.state
    assert SteerAway.steer_side(percept(**fields)) == 0.0
    assert not sa.ready(percept(**fields)) and sa.triggers == 0
    assert r.bit_generator.state == before


@pytest.mark.parametrize(("fields", "side"), [
    # a wall tie leaves the verdict to the robot zone
    ({"wall_left": 5, "wall_right": 5, "robot_left": 0, "robot_right": 9}, 1.0),
    ({"wall_left": 5, "wall_right": 5, "robot_left": 9, "robot_right": 0}, -1.0),
    # a robot tie does not stop a wall verdict
    ({"wall_left": 6, "wall_right": 0, "robot_left": 9, "robot_right": 9}, -1.0),
])
def test_steer_away_a_tie_in_one_zone_leaves_the_other_to_decide(fields, side) -> None:
    sa = SteerAway(no_big_turns(), rng(15))
    assert sa.ready(percept(**fields))
    assert sa.act(percept(**fields)) == (0.5, side)


def test_big_turn_happens_at_about_5_percent_of_triggers() -> None:
    cfg = config()
    p = cfg.controller.steer_away
    sa = SteerAway(cfg, rng(10))
    wall = percept(wall_left=5)
    n_steps, spins = 0, 0
    while sa.triggers < 20000:
        assert sa.ready(wall)
        first = sa.act(wall)
        if first[0] != p.forward:
            spins += 1
            assert first == (p.big_turn_forward, -p.turn)  # on the spot, away from the wall
        else:
            assert first == (p.forward, -p.turn)
        while sa.busy:
            # the whole big turn spins toward the steering side (right: the wall is left)
            assert sa.act(wall) == (p.big_turn_forward, -p.turn)
        n_steps += 1
    assert binomial_ok(sa.big_turns, sa.triggers, 0.05)
    # a big turn of 0 steps is no turn: about 10/11 of the big turns are visible spins
    assert binomial_ok(spins, sa.triggers, 0.05 * 10 / 11)


@pytest.mark.parametrize(("fields", "side"), [
    ({"wall_left": 9, "wall_right": 1}, -1.0), ({"wall_left": 0, "wall_right": 2}, 1.0),
    ({"robot_left": 3, "robot_right": 40}, 1.0), ({"robot_left": 40, "robot_right": 3}, -1.0),
])
def test_big_turn_spins_away_from_the_obstacle_never_toward_it(fields, side) -> None:
    """The code's BIG_TURN keeps the steering sign: over many big turns, every one spins
    to the side with fewer obstacle pixels (not a random side)."""
    cfg = config(**{"controller.steer_away.big_turn_probability": 1.0})
    p = cfg.controller.steer_away
    sa = SteerAway(cfg, rng(16))
    sides = set()
    for _ in range(300):
        assert sa.ready(percept(**fields))
        while sa.busy:
            fwd, turn = sa.act(percept(**fields))
            assert fwd == p.big_turn_forward
            sides.add(turn)
    assert sides == {side * p.turn}


def test_big_turn_keeps_control_for_its_duration() -> None:
    cfg = config(**{"controller.steer_away.big_turn_probability": 1.0})
    ctl = build_subsumption([Escape, ColourBackUp, SteerAway], cfg, rng(11))
    spins = 0
    ctl.act(percept(wall_right=3))
    while ctl.layer("steer_away").busy:
        ctl.act(percept(bz=(0.9, 0.0, 0.0)))  # colour_back_up would be ready: not asked
        assert ctl.behaviour == "steer_away"
        spins += 1
    assert spins <= 10


# ---- colour-seek --------------------------------------------------------------------------
def seek(**overrides) -> ColourSeek:
    return ColourSeek(config(**overrides), rng())


def test_unladen_targets_the_smallest_blob_of_any_colour() -> None:
    cs = seek()
    blobs = (blob(0, 20.0, col=30), blob(1, 12.0, col=70), blob(2, 14.0, col=120))
    assert cs.ready(percept(blobs=blobs))
    assert cs.target is blobs[1]


def test_blobs_near_other_robots_are_dropped() -> None:
    cs = seek()
    blobs = (blob(0, 5.0, col=30, near_robot=True), blob(0, 9.0, col=70))
    assert cs.ready(percept(blobs=blobs)) and cs.target is blobs[1]
    assert not seek().ready(percept(blobs=(blob(0, 5.0, near_robot=True),)))


def test_laden_targets_the_largest_matching_blob() -> None:
    """(A laden frame has no blob of the carried puck: the vision labels it above the
    gripper rows only, tests/camera/test_sensor.py; so every blob of the colour is a candidate.)"""
    cs = seek()
    blobs = (blob(1, 40.0, col=40), blob(1, 60.0, col=100), blob(0, 200.0, col=130))
    assert cs.ready(percept(carrying=1, blobs=blobs))
    assert cs.target is blobs[1]
    assert cs.candidates(percept(carrying=1, blobs=blobs)) == list(blobs[:2])
    assert not seek().ready(percept(carrying=2, blobs=blobs))


def test_laden_keeps_a_cluster_that_reaches_the_gripper_rows() -> None:
    """A cluster just ahead whose blob (the part above the gripper rows) reaches them is
    still a target: the carried puck is kept out by the vision's crop, not by this flag."""
    cs = seek()
    blobs = (blob(1, 20.0, col=40), blob(1, 80.0, row=88, touches_gripper=True))
    assert cs.ready(percept(carrying=1, blobs=blobs))
    assert cs.target is blobs[1]


def test_no_blobs_not_ready() -> None:
    assert not seek().ready(percept())


def test_turn_is_proportional_to_bearing_and_saturates_at_90_degrees() -> None:
    cs = seek()
    for bearing, turn in [(0.0, 0.0), (math.pi / 4, 0.5), (-math.pi / 6, -1 / 3),
                          (math.pi / 2, 1.0), (2.0, 1.0), (-3.0, -1.0)]:
        p = percept(blobs=(blob(bearing=bearing),))
        assert cs.ready(p)
        fwd, t = cs.act(p)
        assert fwd == 1.0 and t == pytest.approx(turn)
        cs.target = None  # forget, so the hysteresis does not interfere


def test_hysteresis_keeps_the_target_between_two_nearly_equal_blobs() -> None:
    cs = seek()
    noise = rng(12)
    kept = []
    for step in range(40):
        drift = step * 0.5  # both blobs drift slowly across the image
        a = blob(1, 50.0 + noise.normal(0, 1), col=40 + drift)
        b = blob(1, 50.0 + noise.normal(0, 1), col=110 + drift)
        assert cs.ready(percept(carrying=1, blobs=(b, a)))
        kept.append(cs.target.col < 80)
    assert all(kept) or not any(kept)
    # without hysteresis the choice would flip with the noise
    flips = seek(**{"controller.colour_seek.hysteresis_px": 1000.0})
    choices = []
    for _ in range(40):
        a = blob(1, 50.0 + noise.normal(0, 1), col=40)
        b = blob(1, 50.0 + noise.normal(0, 1), col=110)
        flips.ready(percept(carrying=1, blobs=(a, b)))
        choices.append(flips.target.col < 80)
    assert 0 < sum(choices) < 40


def test_hysteresis_lost_target_then_fresh_choice() -> None:
    cs = seek()
    assert cs.ready(percept(blobs=(blob(0, 5.0, col=20),)))
    far = (blob(0, 9.0, col=120),)
    assert not cs.ready(percept(blobs=far))  # farther than 10 px: lost this frame
    assert cs.ready(percept(blobs=far)) and cs.target.col == 120  # then chosen afresh


def test_carried_state_change_resets_hysteresis() -> None:
    cs = seek()
    assert cs.ready(percept(blobs=(blob(0, 5.0, col=20), blob(0, 50.0, col=120))))
    assert cs.target.col == 20
    blobs = (blob(0, 5.0, col=20, touches_gripper=True), blob(0, 50.0, col=120))
    assert cs.ready(percept(carrying=0, blobs=blobs))  # just picked it up: seek the cluster
    assert cs.target.col == 120


def test_straight() -> None:
    s = Straight(config(), rng())
    assert s.ready(percept()) and s.act(percept()) == (1.0, 0.0)


# ---- whole controllers --------------------------------------------------------------------
def random_percepts(seed: int, n: int):
    r = rng(seed)
    out = []
    for _ in range(n):
        bz = np.zeros(3)
        if r.random() < 0.3:
            bz[r.integers(3)] = r.uniform(0, 0.8)
        blobs = tuple(blob(int(r.integers(3)), float(r.uniform(5, 80)),
                           col=float(r.uniform(0, 160)), bearing=float(r.uniform(-1.5, 1.5)),
                           near_robot=bool(r.random() < 0.1))
                      for _ in range(int(r.integers(0, 4))))
        out.append(percept(tuple(bz), wall_left=int(r.random() < 0.1) * 5,
                           robot_right=int(r.random() < 0.1) * 7,
                           robot_fraction=float(r.uniform(0, 0.3)),
                           carrying=None if r.random() < 0.5 else int(r.integers(3)),
                           blobs=blobs))
    return out


@pytest.mark.parametrize("name", ["proximal", "seeker"])
def test_same_seed_same_commands(name: str) -> None:
    from patchsort.control.registry import make_controller

    cfg = config(**{"controller.name": name})
    stream = random_percepts(13, 3000)
    runs = []
    for _ in range(2):
        ctl = make_controller(cfg, rng(99))
        runs.append([(ctl.act(p), ctl.behaviour) for p in stream])
    assert runs[0] == runs[1]
    names = {b for _, b in runs[0]}
    expected = {"escape", "colour_back_up", "steer_away", "straight"}
    assert expected <= names
    assert ("colour_seek" in names) == (name == "seeker")
