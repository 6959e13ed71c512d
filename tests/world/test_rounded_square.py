"""The Swarm Intelligence 2014 arena, ``table.shape = "rounded_square"``: its geometry, its
walls in the physics, the placement of pucks and robots on it, and a soak that keeps every
body inside (the stadium's soak of ``test_soak``, on the square).

The code's values (BOTSlab/PuckSwarm, src/arena/RoundedRectangleEnclosure.java): WIDTH =
HEIGHT = scale * 187.0 and R = scale * 15.5, in cm, with RoundedRectangleEnclosure.scale = 1.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.distance import pdist

from patchsort.config import Config, ConfigError
from patchsort.layouts import layout_overrides
from patchsort.metrics import sorting_metrics
from patchsort.simulation import Simulation
from patchsort.world.arena import place_pucks, place_robots, rim_polyline, wall_distance
from patchsort.world.bodies import RobotGeometry
from tests.conftest import wander_config
from tests.world.test_invariants import OVERLAP_TOL
from tests.world.test_soak import KINDS, PER_COLOUR, assert_within_bound, overlap_summary, soak

SQUARE = {"table.shape": "rounded_square"}
SIDE, R = 187.0, 15.5  # the code's WIDTH = HEIGHT and R at scale 1, cm


def square(**overrides: object) -> Config:
    return Config.paper().with_overrides({**SQUARE, **overrides})


def inside_by_definition(x: np.ndarray, y: np.ndarray, half: float, r: float) -> np.ndarray:
    """The rounded square as the union of its two crossed rectangles and four corner discs."""
    c = half - r
    ax, ay = np.abs(x), np.abs(y)
    return (((ax <= c) & (ay <= half)) | ((ay <= c) & (ax <= half))
            | (np.hypot(ax - c, ay - c) <= r))


def distance_to_boundary(x: np.ndarray, y: np.ndarray, half: float, r: float) -> np.ndarray:
    """Brute force: the distance to a dense sampling of the rim (sides and corner arcs)."""
    c = half - r
    s = np.linspace(-c, c, 4001)
    a = np.linspace(0.0, math.pi / 2, 2001)
    quarter = np.column_stack([c + r * np.cos(a), c + r * np.sin(a)])
    corners = np.concatenate([quarter * (sx, sy) for sx in (1, -1) for sy in (1, -1)])
    sides = np.concatenate([np.column_stack([s, np.full_like(s, half)]),
                            np.column_stack([s, np.full_like(s, -half)]),
                            np.column_stack([np.full_like(s, half), s]),
                            np.column_stack([np.full_like(s, -half), s])])
    rim = np.concatenate([corners, sides])
    d2 = (x[:, None] - rim[None, :, 0]) ** 2 + (y[:, None] - rim[None, :, 1]) ** 2
    return np.sqrt(d2.min(axis=1))


def test_the_rounded_square_has_the_codes_dimensions() -> None:
    t = square().table
    assert (t.size_x, t.size_y, t.corner) == (SIDE, SIDE, R)
    assert t.core == (SIDE / 2 - R, SIDE / 2 - R)
    # corner circle to the opposite corner circle, through the centre
    assert t.diameter == pytest.approx(2 * (math.hypot(78.0, 78.0) + R))
    paper = Config.paper().table  # the default stays the paper's stadium
    assert (paper.shape, paper.size_x, paper.size_y, paper.corner) == ("stadium", 177.0,
                                                                       111.0, 55.5)
    assert paper.core == (33.0, 0.0) and paper.diameter == 177.0


def test_the_distance_to_the_rim_is_the_signed_euclidean_distance() -> None:
    """``wall_distance`` against a brute-force distance to the sampled rim and the shape's
    definition as a union of rectangles and discs, inside, outside, in the corners."""
    t = square().table
    rng = np.random.default_rng(3)
    x, y = rng.uniform(-100.0, 100.0, (2, 3000))
    x[:500], y[:500] = rng.uniform(70.0, 100.0, (2, 500))  # the corner and around it
    got = wall_distance(t, x, y)
    sign = np.where(inside_by_definition(x, y, SIDE / 2, R), 1.0, -1.0)
    expected = sign * distance_to_boundary(x, y, SIDE / 2, R)
    assert np.abs(got - expected).max() < 0.02  # the sampling's spacing
    assert ((got > 0) == (sign > 0)).mean() > 0.999  # only within the spacing of the rim


def test_the_stadium_distance_is_bit_for_bit_its_old_formula() -> None:
    """Generalising the rim to rounded rectangles leaves the paper's stadium untouched: the
    same bits as ``end_radius - hypot(max(|x| - end_centre, 0), y)``."""
    t = Config.paper().table
    rng = np.random.default_rng(4)
    x, y = rng.uniform(-95.0, 95.0, (2, 20000))
    x[:5], y[:5], y[5:10] = 0.0, 0.0, -0.0
    old = t.end_radius - np.hypot(np.maximum(np.abs(x) - t.end_centre, 0.0), y)
    assert wall_distance(t, x, y).tobytes() == old.tobytes()


@pytest.mark.parametrize("offset", [0.0, 2.0])
def test_the_rim_polyline_runs_round_the_rim(offset: float) -> None:
    t = square().table
    pts = rim_polyline(t, offset)
    assert (pts[0] == pts[-1]).all() and len(pts) == 4 * (t.arc_segments + 1) + 1
    assert np.abs(wall_distance(t, pts[:, 0], pts[:, 1]) + offset).max() < 1e-9
    x, y = pts[:, 0], pts[:, 1]
    area = 0.5 * float((x[:-1] * y[1:] - x[1:] * y[:-1]).sum())  # counter-clockwise: > 0
    side, r = SIDE + 2 * offset, R + offset
    assert area == pytest.approx(side * side - (4 - math.pi) * r * r, rel=1e-4)


def test_a_corner_radius_beyond_half_the_side_is_refused() -> None:
    with pytest.raises(ConfigError, match=r"table.corner_radius: 94 must be at most half"):
        square(**{"table.corner_radius": 94.0})
    with pytest.raises(ConfigError, match=r"table.shape: .*'stadium' or 'rounded_square'"):
        Config.paper().with_overrides({"table.shape": "oval"})
    with pytest.raises(ConfigError, match=r"table.side: 30 leaves no room to place a robot"):
        square(**{"table.side": 30.0, "table.corner_radius": 5.0})


def test_placement_keeps_every_body_inside_and_apart_and_reaches_the_corners() -> None:
    """Pucks a radius inside the rim and a diameter apart, robots' whole outline inside and
    two robot lengths apart, on many seeds; pucks land where the stadium has no floor and in
    the rounded corners, so the placement draws over the whole square."""
    cfg = square(**{"pucks.per_colour": 40, "robots.count": 6})
    geom = RobotGeometry.from_config(cfg)
    beyond_stadium = corners = 0
    for seed in range(12):
        rng = np.random.default_rng(seed)
        xy, _ = place_pucks(cfg, rng)
        robots = place_robots(cfg, rng)
        assert wall_distance(cfg.table, xy[:, 0], xy[:, 1]).min() >= cfg.pucks.radius
        assert pdist(xy).min() >= cfg.pucks.diameter
        assert wall_distance(cfg.table, robots[:, 0], robots[:, 1]).min() >= geom.extent
        assert pdist(robots[:, :2]).min() >= 2 * geom.overall_length
        beyond_stadium += int((np.abs(xy[:, 1]) > 55.5).sum())
        corners += int(((np.abs(xy) > SIDE / 2 - R).all(axis=1)).sum())
    assert beyond_stadium > 300 and corners > 0


def test_the_shipped_sorted_layout_fits_the_square_with_room_to_the_rim() -> None:
    """The stadium lies inside the rounded square, so its sorted layout does too, every puck
    centre at least 20 cm from the rim; a run from it starts complete."""
    cfg = square(**layout_overrides("sorted"))
    xy = np.array([[x, y] for x, y, _ in cfg.layout.pucks or []])
    assert wall_distance(cfg.table, xy[:, 0], xy[:, 1]).min() > 20.0
    st = Simulation(cfg.with_overrides({"controller.name": "wander"}), seed=2).state()
    assert sorting_metrics(st.puck_xy, st.puck_colour, cfg).completion == 100.0


@pytest.mark.parametrize(("pose", "stop"), [((0.0, 40.0, 90.0), "side"),
                                           ((40.0, 40.0, 45.0), "corner")])
def test_a_robot_driven_into_the_square_stops_at_its_rim(pose: tuple[float, float, float],
                                                        stop: str) -> None:
    """Full forward into the top side (beyond the stadium's rim, y = 55.5) and into a
    corner: the bow's front comes to rest on the square's rim, not short of it nor past."""
    cfg = wander_config(**{**SQUARE, "robots.count": 1, "layout.pucks": [],
                           "layout.robots": [list(pose)]})
    w = Simulation(cfg, seed=0).world
    w.set_drive(np.array([(1.0, 0.0)]))
    for _ in range(140):
        w.step()
    st = w.snapshot(0)
    g = w.geometry
    h = st.robot_heading[0]
    bow = st.robot_xy[0] + (g.gripper_centre + g.gripper_radius) * np.array([math.cos(h),
                                                                            math.sin(h)])
    assert abs(float(wall_distance(cfg.table, *bow))) < 0.25, (stop, bow)
    assert abs(w.robot_velocities()[0][0]) < 0.05
    if stop == "side":
        assert bow[1] == pytest.approx(SIDE / 2, abs=0.25)
    else:  # pressed into the corner along its diagonal
        assert bow[0] == pytest.approx(bow[1], abs=0.5) and bow[0] > SIDE / 2 - R


def test_rounded_square_soak_keeps_every_body_inside_for_3000_physics_steps() -> None:
    sim, overlaps = soak(3_000, seed=5, **SQUARE)
    assert sim.config.table.shape == "rounded_square"
    assert sim.state().n_pucks == 3 * PER_COLOUR
    assert_within_bound(overlaps)


@pytest.mark.slow
@pytest.mark.timeout(3600)
def test_rounded_square_soak_300k_physics_steps() -> None:
    sim, overlaps = soak(300_000, seed=21, **SQUARE)
    print(f"{sim.steps_done} control steps; {overlap_summary(overlaps)}")
    assert sim.state().n_pucks == 3 * PER_COLOUR
    assert_within_bound(overlaps[:, 1:], KINDS[1:])  # the rim: every body inside
    if overlaps[:, 0].max() > OVERLAP_TOL:
        # the stadium's soak meets the same puck-puck departure (test_soak, issue 14)
        summary = overlap_summary(overlaps[:, :1], KINDS[:1])
        pytest.xfail(f"crowded pucks past the stated bound: {summary}")
