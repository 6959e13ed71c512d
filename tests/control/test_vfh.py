"""VFH+ on hand-made local maps (no camera): free space, walls, gaps, hysteresis, turning
circles, and the code's MovementCommand mapping (PuckSwarm VFHPlus.java, MovementUtils.java)."""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
import pytest

from patchsort.config import Config
from patchsort.control.vfh import (
    START_ANGLE,
    VFHMemory,
    VFHParams,
    VFHPlus,
    angular_difference,
    binary_histogram,
    candidates,
    check_target,
    histogram_and_limits,
    masked_histogram,
    movement_command,
    openings,
    primary_histogram,
    speed_scale,
    steer_to,
    torque_scale,
    turn_limits,
    vfh_plus,
)
from patchsort.localmap import NOTHING, ROBOT, WALL, LocalMap, MapGrid, puck_code

GRID = MapGrid.build(1.0, 35.6, 30.5)
P = VFHParams()


def local_map(points: Iterable[tuple[float, float]] = (), code: int = WALL,
              base: LocalMap | None = None) -> LocalMap:
    """A map with cells of ``code`` at camera-frame points (x, y), cm."""
    occ = np.zeros(GRID.shape, dtype=np.uint8) if base is None else base.occupancy.copy()
    pts = np.array(list(points), dtype=float).reshape(-1, 2)
    i, j = GRID.cell_of(pts[:, 0], pts[:, 1])
    occ[i, j] = code
    return LocalMap(occ, GRID)


def wall(x: float, y0: float, y1: float) -> list[tuple[float, float]]:
    """Cells of a wall across the heading at ``x``, from ``y0`` to ``y1``."""
    return [(x, y) for y in np.arange(y0, y1 + 0.5, 1.0)]  # cells lie on half cm in y


def arc(r: float, gap_deg: float) -> list[tuple[float, float]]:
    """Obstacle cells on a half circle of radius ``r`` ahead, but for a gap straight ahead
    ``gap_deg`` wide."""
    out = []
    for t in np.radians(np.arange(-90.0, 90.01, 0.5)):
        if abs(math.degrees(t)) > gap_deg / 2:
            out.append((r * math.cos(t), r * math.sin(t)))
    return out


def oracle(local_map: LocalMap, params: VFHParams,
           ignore_pucks: bool) -> tuple[np.ndarray, tuple[float, float]]:
    """Primary histogram and turn limits in plain numpy, per obstacle cell from its
    coordinates (VFHPlus.computePrimary and computeMasked)."""
    x, y = local_map.obstacles(ignore_pucks)
    d2 = x * x + y * y
    base = np.maximum(0.0, 1.0 - d2 / params.magnitude_range**2)
    beta = np.arctan2(y, x)
    with np.errstate(divide="ignore"):
        gamma = np.arcsin(np.minimum(1.0, params.safety_gamma / np.sqrt(d2)))
    start, stop = params.indices(beta + gamma), params.indices(beta - gamma) + 1
    k = np.arange(params.sectors)
    cover = (start[:, None] <= k) & (k <= stop[:, None])
    hist = np.max(np.where(cover, base[:, None], 0.0), axis=0, initial=0.0)
    cx, cy = -params.turn_centre_back, params.turn_radius
    r2 = (params.turn_radius + params.safety_mask) ** 2
    right = (beta < 0) & (beta > -START_ANGLE) & ((x - cx) ** 2 + (y + cy) ** 2 < r2)
    left = (beta > 0) & (beta < START_ANGLE) & ((x - cx) ** 2 + (y - cy) ** 2 < r2)
    return hist, (float(beta[left].min()) if left.any() else START_ANGLE,
                  float(beta[right].max()) if right.any() else -START_ANGLE)


@pytest.mark.parametrize("seed", range(6))
def test_histogram_kernel_agrees_with_the_numpy_oracle(seed: int) -> None:
    rng = np.random.default_rng(seed)
    occ = rng.choice([NOTHING, WALL, ROBOT, puck_code(0), puck_code(2)], size=GRID.shape,
                     p=[0.9, 0.04, 0.02, 0.02, 0.02]).astype(np.uint8)
    m = LocalMap(occ, GRID)
    params = VFHParams(safety_gamma=float(rng.uniform(0.5, 8.0)),
                       sectors=int(rng.choice([37, 73, 145])))
    for ignore in (False, True):
        hist, limits = histogram_and_limits(m, params, ignore)
        want_hist, want_limits = oracle(m, params, ignore)
        np.testing.assert_array_equal(hist, want_hist)
        assert limits == want_limits


def staged(local_map: LocalMap, target: float, params: VFHParams, memory: VFHMemory,
           prefer_target: bool) -> tuple[bool, float] | None:
    """VFH+ from the plain stage functions, one after the other (the compiled decision's
    oracle), updating ``memory`` as the code does."""
    primary, limits = oracle(local_map, params, False)
    memory.binary = binary_histogram(primary, params, memory.binary)
    masked = masked_histogram(memory.binary, limits, params)
    t = params.index(target)
    last = params.index(0.0) if memory.last_sector is None else memory.last_sector
    dirs = candidates(openings(masked), t, last, params)
    if not dirs:
        return None
    if prefer_target and t in dirs:
        best, hit = t, True
    else:
        mu1 = params.mu_target if params.goal_directed else 0.0
        costs = [mu1 * angular_difference(params.angle(k), target)
                 + params.mu_ahead * abs(params.angle(k))
                 + params.mu_last * angular_difference(params.angle(k), memory.last_turn)
                 for k in dirs]
        best, hit = dirs[costs.index(min(costs))], False
    memory.last_sector, memory.last_turn = best, params.angle(best)
    return hit, memory.last_turn


@pytest.mark.parametrize("goal_directed", [True, False])
def test_compiled_decision_agrees_with_the_stages(goal_directed: bool) -> None:
    """Over a sequence of random maps (so hysteresis and the last choice carry over)."""
    rng = np.random.default_rng(5)
    params = VFHParams(goal_directed=goal_directed)
    mine, theirs = VFHMemory(), VFHMemory()
    outcomes = set()
    for step in range(90):
        centre = rng.uniform(-1.5, 1.5)
        pts = arc(float(rng.uniform(8.0, 30.0)), gap_deg=float(rng.uniform(0.0, 120.0)))
        pts = [(x, y) for x, y in pts if abs(math.atan2(y, x) - centre) > 0.3]
        m = local_map(pts + [tuple(p) for p in rng.uniform((0, -30), (35, 30), (5, 2))])
        target = float(rng.uniform(-1.6, 1.6)) if step % 2 else 0.0
        prefer = step % 3 == 0
        got = check_target(m, target, params, mine) if prefer else vfh_plus(
            m, target, params, mine)
        want = staged(m, target, params, theirs, prefer)
        assert got == (want if prefer or want is None else want[1])
        np.testing.assert_array_equal(mine.binary, theirs.binary)  # type: ignore[arg-type]
        assert (mine.last_sector, mine.last_turn) == (theirs.last_sector, theirs.last_turn)
        outcomes.add(None if want is None else want[0])
    assert outcomes == {None, True, False}


def test_defaults_are_the_config_section() -> None:
    assert VFHParams.from_config(Config.paper()) == P
    assert P.sectors == 73 and P.index(0.0) == 36
    assert [P.index(P.angle(k)) for k in range(P.sectors)] == list(range(P.sectors))


def test_free_space_keeps_the_target_bearing() -> None:
    for target in (0.0, 0.3, -0.6, 1.2):
        chosen = vfh_plus(local_map(), target, P)
        assert chosen is not None
        assert chosen == pytest.approx(target, abs=P.alpha)


def test_wall_ahead_turns_to_the_open_side() -> None:
    blocked_right = local_map(wall(14.0, -30.5, 5.5))  # open on the left only
    chosen = vfh_plus(blocked_right, 0.0, P)
    assert chosen is not None and chosen > math.radians(20)
    blocked_left = local_map(wall(14.0, -5.5, 30.5))
    chosen = vfh_plus(blocked_left, 0.0, P)
    assert chosen is not None and chosen < -math.radians(20)
    # the chosen sector is free of the enlarged wall
    hist = primary_histogram(blocked_left, P)
    assert hist[P.index(chosen)] < P.tau_lo


def test_far_obstacles_do_not_block() -> None:
    """Cells beyond sqrt(1 - tau_hi) of the magnitude range (22.4 cm) never block."""
    assert vfh_plus(local_map(arc(25.0, gap_deg=0.0)), 0.0, P) == 0.0
    assert vfh_plus(local_map(arc(20.0, gap_deg=0.0)), 0.0, P) is None
    # a wall of the map's width leaves its ends' bearings open
    assert vfh_plus(local_map(wall(20.0, -30.5, 30.5)), 0.0, P) is not None


def test_gap_too_narrow_is_blocked_a_wide_one_is_taken() -> None:
    assert vfh_plus(local_map(arc(15.0, gap_deg=8.0)), 0.0, P) is None
    through = vfh_plus(local_map(arc(15.0, gap_deg=60.0)), 0.4, P)
    assert through is not None and abs(through) < math.radians(30)


def test_robot_sized_gap_needs_a_robot_sized_enlargement() -> None:
    """The code enlarges obstacles by 2 cm only (not the VFH+ paper's robot radius plus
    safety), so a 7 cm gap at 15 cm, narrower than our 10.8 cm robot, counts as open; with
    the robot's half width added it does not."""
    gap = local_map(arc(15.0, gap_deg=2 * math.degrees(math.atan(3.5 / 15.0))))
    assert vfh_plus(gap, 0.0, P) == pytest.approx(0.0, abs=P.alpha)
    wide_robot = VFHParams(safety_gamma=2.0 + 10.8 / 2)
    assert vfh_plus(gap, 0.0, wide_robot) is None


def test_binary_histogram_has_hysteresis() -> None:
    near = local_map(wall(15.0, -3.0, 3.0))  # magnitude 0.93: blocked
    middle = local_map(wall(27.0, -3.0, 3.0))  # magnitude 0.78: between tau_lo and tau_hi
    ahead = P.index(0.0)
    assert 0.7 < primary_histogram(middle, P)[ahead] < 0.85
    memory = VFHMemory()
    vfh_plus(near, 0.0, P, memory)
    assert memory.binary is not None and memory.binary[ahead] == 1
    vfh_plus(middle, 0.0, P, memory)
    assert memory.binary[ahead] == 1  # kept from the step before
    assert binary_histogram(primary_histogram(middle, P), P)[ahead] == 0  # fresh: free
    assert vfh_plus(middle, 0.0, P) == 0.0
    memory.reset()
    assert memory.binary is None and memory.last_turn == 0.0


def test_last_choice_is_preferred_between_equal_openings() -> None:
    """A post straight ahead leaves two equal openings; the mu_last cost keeps the side
    chosen before."""
    post = local_map(wall(12.0, -2.5, 2.5))
    vfh = VFHPlus(P)
    vfh.memory.last_turn = 0.5
    left = vfh.compute_turn_angle(post, 0.0)
    vfh.memory.last_turn = -0.5
    right = vfh.compute_turn_angle(post, 0.0)
    assert left is not None and right is not None
    assert left > 0 > right and left == pytest.approx(-right)


def test_obstacle_inside_the_left_turning_circle_masks_sharp_left_turns() -> None:
    beside = local_map([(2.0, 9.5)])  # inside the left circle widened by safety_mask
    left, right = turn_limits(beside, P)
    assert left == pytest.approx(math.atan2(9.5, 2.0)) and right == -math.pi / 2
    chosen = vfh_plus(beside, 1.5, P)
    assert chosen is not None and chosen <= left
    assert turn_limits(local_map([(20.0, 20.5)]), P) == (math.pi / 2, -math.pi / 2)  # outside


def test_pucks_block_unless_ignored() -> None:
    pucks = local_map(arc(12.0, gap_deg=0.0), code=puck_code(1))
    assert vfh_plus(pucks, 0.0, P) is None
    assert vfh_plus(pucks, 0.0, P, ignore_pucks=True) == 0.0
    assert vfh_plus(pucks.without(puck_code(1)), 0.0, P) == 0.0


def test_check_target_reports_whether_the_target_is_free() -> None:
    assert check_target(local_map(), 0.2, P) == (True, pytest.approx(0.2, abs=P.alpha))
    blocked = local_map(wall(14.0, -30.5, 5.5))
    free, bearing = check_target(blocked, 0.0, P) or (None, None)
    assert free is False and bearing is not None and bearing > 0


def test_freer_side_counts_walls_and_robots_not_pucks() -> None:
    left_wall = local_map(wall(10.0, 4.5, 30.5))
    assert left_wall.freer_side() == -1
    assert local_map(wall(10.0, -30.5, -4.5)).freer_side() == 1
    assert local_map(wall(10.0, 4.5, 30.5), code=puck_code(0)).freer_side() == 1
    assert local_map().freer_side() == 1  # a tie goes left


def test_closest_robot_and_cells() -> None:
    m = local_map([(20.0, 3.0)], code=ROBOT, base=local_map([(8.0, 0.0)]))
    assert m.closest_robot() == (20.0, pytest.approx(2.5))
    assert local_map().closest_robot() is None
    assert m.occupancy[GRID.cell_of(np.array([8.0]), np.array([0.0]))][0] == WALL
    assert (m.without(WALL).occupancy == WALL).sum() == 0
    assert (m.occupancy != NOTHING).sum() == 2


def test_movement_command_is_the_codes() -> None:
    assert speed_scale(0.0) == 1.0 and speed_scale(math.pi / 8) == pytest.approx(0.5)
    assert speed_scale(math.pi / 2) == 0.25  # never stops
    assert torque_scale(math.pi / 8) == pytest.approx(0.5) and torque_scale(-2.0) == -1.0
    assert movement_command(-1.0, 0.0) == (-1.0, 0.0)
    assert movement_command(0.0, math.pi / 2) == (0.0, 1.0)  # BHD's turn on the spot
    assert steer_to(None, -1) == (0.125, -1.0)  # blocked: slow, toward the freer side
    assert steer_to(0.1) == movement_command(1.0, 0.05 * math.pi)


def test_steer_turns_away_from_a_wall_and_when_blocked_toward_the_freer_side() -> None:
    vfh = VFHPlus(P)
    forward, turn = vfh.steer(local_map(wall(14.0, -30.5, 5.5)), 0.0)
    assert 0.25 <= forward <= 1.0 and turn > 0
    boxed = local_map(arc(10.0, gap_deg=0.0) + wall(5.0, -30.5, -19.5))
    assert vfh.steer(boxed, 0.0) == steer_to(None, 1)


def test_the_plain_parameters_are_the_configs_defaults() -> None:
    """``VFHParams()`` (what these tests steer with) takes its defaults from
    ``controller.vfh`` (``VFHConfig``), the one place the code's constants are written, and
    ``from_config`` carries every field the two share, so they cannot drift apart."""
    from dataclasses import fields

    from patchsort.config import VFHConfig

    shared = [f.name for f in fields(VFHParams) if f.name != "goal_directed"]
    assert set(shared) <= set(VFHConfig.model_fields)
    assert set(VFHConfig.model_fields) - set(shared) == {"cell_size", "map_forward", "map_side"}
    for name in shared:
        assert getattr(P, name) == VFHConfig.model_fields[name].default, name
    assert VFHParams() == VFHParams.from_config(Config.paper())
    changed = {"sectors": 61, "magnitude_range": 50.0, "safety_gamma": 3.0, "safety_mask": 4.0,
               "tau_lo": 0.6, "tau_hi": 0.9, "s_max": 5, "mu_target": 4.0, "mu_ahead": 1.0,
               "mu_last": 2.5, "turn_radius": 11.0, "turn_centre_back": 3.73}
    assert set(changed) == set(shared)
    cfg = Config.paper().with_overrides({f"controller.vfh.{k}": v for k, v in changed.items()})
    got = VFHParams.from_config(cfg)
    assert {name: getattr(got, name) for name in shared} == changed
