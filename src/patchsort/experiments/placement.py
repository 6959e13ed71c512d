"""Where a trial's robots start: the simulator's own placement, or seeded and clear of the pucks.

The simulator's placement (``placement="random"``) ignores the pucks, so from a layout such
as the shipped ``sorted`` one it may start a robot on a cluster, and the stability
benchmark would count that spawn overlap as damage. ``placement="clear"`` places the robots
by seeded rejection sampling, every robot's circumscribed circle at least ``CLEARANCE`` cm
from every puck, and writes the poses into the trial's config (``layout.robots``), so the
stored config repeats the trial on its own. A layout that gives robots keeps them.

The placement is resolved when an experiment's tasks are built (``grid.ExperimentSpec``),
not in the worker: a task's config is the whole truth of its trial.
"""

from __future__ import annotations

import math

import numpy as np

from patchsort.config import Config, ConfigError
from patchsort.world.arena import wall_distance
from patchsort.world.bodies import RobotGeometry

#: gap (cm) between a clear-placed robot's circumscribed circle and the nearest puck
CLEARANCE = 2.0
#: the placements: the simulator's own (the default of every experiment), clear of the pucks
PLACEMENTS = ("random", "clear")


def _puck_xy(config: Config) -> np.ndarray:
    pucks = config.layout.pucks or []
    return np.array([[x, y] for x, y, _ in pucks], dtype=float).reshape(-1, 2)


def near_pucks(config: Config, robot_xy: np.ndarray, clearance: float = 0.0) -> int:
    """How many robots' circumscribed circles come within ``clearance`` of a layout puck."""
    pucks = _puck_xy(config)
    if len(pucks) == 0 or len(robot_xy) == 0:
        return 0
    reach = RobotGeometry.from_config(config).extent + config.pucks.radius + clearance
    d = np.hypot(*(robot_xy[:, None, :] - pucks[None, :, :]).transpose(2, 0, 1))
    return int((d.min(axis=1) < reach).sum())


def clear_robot_poses(config: Config, seed: int, clearance: float = CLEARANCE,
                      tries: int = 20000) -> list[tuple[float, float, float]]:
    """Seeded robot poses (x, y, heading in degrees) with the whole robot inside the rim, at
    least two robot lengths apart (as the simulator's placement) and clear of every puck.

    Raises:
        ConfigError: ``tries`` draws did not place every robot.
    """
    rng = np.random.default_rng([seed, 0x57AB1E])
    geom = RobotGeometry.from_config(config)
    # two robot lengths, hull and gripper (as ``place_robots``)
    t, min_robot = config.table, 2.0 * geom.overall_length
    poses: list[tuple[float, float, float]] = []
    for _ in range(tries):
        if len(poses) == config.robots.count:
            break
        x, y = rng.uniform(-t.size_x / 2, t.size_x / 2), rng.uniform(-t.size_y / 2, t.size_y / 2)
        if (float(wall_distance(t, x, y)) >= geom.extent
                and near_pucks(config, np.array([[x, y]]), clearance) == 0
                and all(math.hypot(x - a, y - b) >= min_robot for a, b, _ in poses)):
            poses.append((float(x), float(y), float(rng.uniform(-180.0, 180.0))))
    if len(poses) < config.robots.count:
        raise ConfigError(f"--robot-placement: cannot place {config.robots.count} robots "
                          "clear of the layout's pucks; use --robot-placement random")
    return poses


def placed(config: Config, seed: int, placement: str) -> Config:
    """``config`` (already carrying ``seed``) with its robots placed as ``placement`` says:
    unchanged for "random" or when the layout gives robots, else clear of the pucks."""
    if placement == "clear" and config.layout.robots is None:
        return config.with_overrides({"layout.robots": clear_robot_poses(config, seed)})
    return config


def spawn_near_pucks(config: Config, seed: int) -> int:
    """Robots that the simulator's own placement for ``seed`` puts within reach of a puck
    (their circumscribed circle touching or overlapping one): what clear placement avoids."""
    from patchsort.simulation import trial_generators
    from patchsort.world.arena import initial_layout

    pucks, poses, _ = trial_generators(seed, config.robots.count)
    return near_pucks(config, initial_layout(config, pucks, poses).robots[:, :2])
