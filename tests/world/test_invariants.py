"""Long-run invariants: nothing leaves the table, tunnels, goes NaN; a gripper holds <= 1 puck."""

from __future__ import annotations

import math

import numpy as np
import pytest

from patchsort.simulation import Simulation
from patchsort.world.arena import wall_distance
from patchsort.world.physics import held_pucks
from tests.conftest import wander_config

#: contacts are soft: a robot pushing pucks into the rim squeezes them a little. Passing
#: through another body needs an overlap of a whole radius (3.15 cm); allow a third of that.
OVERLAP_TOL = 1.05


def _check(sim: Simulation, tol: float) -> None:
    st = sim.state()
    cfg = sim.config
    assert np.isfinite(st.puck_xy).all() and np.isfinite(st.robot_xy).all()
    assert st.n_pucks == 30
    r = cfg.pucks.radius
    assert wall_distance(cfg.table, st.puck_xy[:, 0], st.puck_xy[:, 1]).min() >= r - tol
    gaps = np.hypot(*(st.puck_xy[:, None] - st.puck_xy[None]).transpose(2, 0, 1))
    np.fill_diagonal(gaps, np.inf)
    assert gaps.min() >= 2 * r - tol, "two pucks overlap: one passed through the other"
    geom = sim.world.geometry
    for (x, y), h in zip(st.robot_xy, st.robot_heading, strict=True):
        c, s = math.cos(h), math.sin(h)
        x0, y0, x1, y1 = geom.hull
        for u, v in ((x0, y0), (x1, y0), (x1, y1), (x0, y1)):
            assert wall_distance(cfg.table, x + c * u - s * v, y + s * u + c * v) >= -tol
        # no puck centre inside another robot's hull
        d = st.puck_xy - (x, y)
        lx, ly = d[:, 0] * c + d[:, 1] * s, -d[:, 0] * s + d[:, 1] * c
        assert not ((np.abs(lx) < x1 - tol) & (np.abs(ly) < y1 - tol)).any()
    assert max(len(h) for h in held_pucks(st, geom)) <= 1


def test_short_run_invariants() -> None:
    sim = Simulation(wander_config(**{"robots.count": 5}), seed=3)
    for _ in range(300):
        sim.step(1)
        _check(sim, tol=OVERLAP_TOL)


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason=(
    "known departure, measured 2026-12-16 (studies/overlap_scan.py, every control step): "
    "puck-puck overlap exceeds OVERLAP_TOL in 5 of 66,666 control steps, at most 1.23 cm "
    "(39 % of a radius, nothing passes through), each time with a robot 13-15 cm away "
    "pushing a chain of pucks; 353 steps exceed 0.6 cm. Two Chipmunk steps per physics "
    "step hold short runs to 0.5 cm (docs/fidelity/physics.md) but not a long push into a "
    "chain, which the code's 100 JBox2D position iterations resolve"))
def test_long_run_invariants_200k_physics_steps() -> None:
    cfg = wander_config(**{"robots.count": 5})
    sim = Simulation(cfg, seed=11)
    control_steps = 200_000 // cfg.physics.substeps
    for _ in range(control_steps):
        sim.step(1)
        _check(sim, tol=OVERLAP_TOL)
    assert sim.steps_done * cfg.physics.substeps >= 199_998
