"""The physical world on pymunk (Chipmunk2D): table rim, pucks and robots with scoops.

This is the only module that imports the physics engine. The paper's simulator used JBox2D;
its floor friction is Box2D damping, ``v <- v / (1 + dt * c)`` applied after the forces of
each step. Chipmunk computes ``v <- v * damping**dt + dt * F / m``; with
``damping**dt = 1 / (1 + dt * c)`` and the drive force scaled by the same factor, the two are
the same recurrence, so the conversion is exact, not a fit.

Chipmunk resolves penetration with bias velocities rather than Box2D's position solver, so
at the paper's long step (1/14 s) a robot pushing pucks into the rim squeezes them by about
a centimetre. Each physics step is therefore split into ``engine_substeps`` Chipmunk steps
(default 2), with the damping split so that the velocity kept over the whole step is still
exactly Box2D's ``1 / (1 + dt * c)``; ``engine_substeps = 1`` is the paper's single step.

Bodies sleep as in Box2D, whose default the paper's JBox2D world kept: a body idle (below
``sleep_speed``) for ``sleep_time`` stops being simulated until something touches it. Most
pucks rest most of the time, so a physics step of the paper's world costs 25-50 % less;
``sleep_time = 0`` simulates every body every step. Robots never sleep: their drive is set
on every step, which wakes a body in Chipmunk.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pymunk
import pymunk.batch as pbatch

from patchsort.config import Config
from patchsort.world.arena import Layout, rim_polyline
from patchsort.world.bodies import RobotGeometry
from patchsort.world.gather import gather_poses
from patchsort.world.state import WorldState

WALL_RADIUS = 2.0  # half-thickness of the rim segments, cm: far thicker than a step's travel
CAT_WALL, CAT_PUCK, CAT_ROBOT = 0b001, 0b010, 0b100
_POSE = pbatch.BodyFields.BODY_ID | pbatch.BodyFields.POSITION | pbatch.BodyFields.ANGLE
_POSE_LAYOUT = pbatch.get_body_layout(_POSE)
_POS_COL = _POSE_LAYOUT[pbatch.BodyFields.POSITION][0]
_ANGLE_COL = _POSE_LAYOUT[pbatch.BodyFields.ANGLE][0]


def _clip(x: float) -> float:
    """x clipped to [-1, 1] as ``numpy.clip`` does (NaN passes through)."""
    return -1.0 if x < -1.0 else 1.0 if x > 1.0 else x


def box2d_damping_factor(c: float, dt: float) -> float:
    """Velocity kept after one step of Box2D damping: 1 / (1 + dt * c)."""
    return 1.0 / (1.0 + dt * c)


class PhysicsWorld:
    """Owns the pymunk space; takes drive commands in, hands ``WorldState`` snapshots out."""

    def __init__(self, config: Config, layout: Layout) -> None:
        self.config = config
        self.geometry = RobotGeometry.from_config(config)
        ph = config.physics
        self.dt = ph.dt
        self.engine_substeps = ph.engine_substeps
        self.engine_dt = ph.dt / ph.engine_substeps
        self.space = pymunk.Space()
        self.space.iterations = ph.iterations
        if ph.sleep_time > 0.0:  # resting pucks cost nothing until something touches them
            self.space.sleep_time_threshold = ph.sleep_time
            self.space.idle_speed_threshold = ph.sleep_speed
        # velocity kept per Chipmunk step, so that over one physics step it is Box2D's factor
        root = 1.0 / ph.engine_substeps
        lin = box2d_damping_factor(ph.linear_damping, ph.dt) ** root
        ang = box2d_damping_factor(ph.angular_damping, ph.dt) ** root
        self._lin_keep, self._ang_keep = lin, ang
        # Chipmunk damps linear and angular velocity alike; a differing angular damping is
        # applied as a correction factor in a velocity callback (slower, so only if needed).
        self.space.damping = lin ** (1.0 / self.engine_dt)
        self._add_walls()
        self.pucks = [self._add_puck(x, y) for x, y in layout.puck_xy]
        self.puck_colour = np.asarray(layout.puck_colour, dtype=np.int64).copy()
        self.robots = [self._add_robot(x, y, h) for x, y, h in layout.robots]
        self.colours = tuple(config.pucks.colours)
        if ang != lin:
            for body in self.pucks + self.robots:
                body.velocity_func = self._angular_correction
        self._batch = pbatch.Buffer()
        # body ids, pucks then robots: how snapshot rows are matched to our bodies
        self._our_ids = np.array([b.id for b in self.pucks + self.robots], dtype=np.uintp)
        self.max_force = [self._settling_force(b, config.robots.max_speed) for b in self.robots]
        self.max_torque = [self._settling_torque(b, config.robots.max_turn_rate)
                           for b in self.robots]
        self.set_drive(np.zeros((len(self.robots), 2)))

    # ---- construction --------------------------------------------------------
    def _add_walls(self) -> None:
        t = self.config.table
        pts = rim_polyline(t, offset=WALL_RADIUS)
        body = self.space.static_body
        for a, b in zip(pts[:-1], pts[1:], strict=True):
            seg = pymunk.Segment(body, (a[0], a[1]), (b[0], b[1]), WALL_RADIUS)
            seg.friction = t.wall_friction
            seg.elasticity = t.wall_restitution
            seg.filter = pymunk.ShapeFilter(categories=CAT_WALL)
            self.space.add(seg)

    def _add_puck(self, x: float, y: float) -> pymunk.Body:
        p = self.config.pucks
        body = pymunk.Body()
        body.position = (float(x), float(y))
        shape = pymunk.Circle(body, p.radius)
        shape.density = p.density
        shape.friction = p.friction
        shape.elasticity = p.restitution
        shape.filter = pymunk.ShapeFilter(categories=CAT_PUCK)
        self.space.add(body, shape)
        return body

    def _add_robot(self, x: float, y: float, heading: float) -> pymunk.Body:
        r, g = self.config.robots, self.geometry
        body = pymunk.Body()
        body.position = (float(x), float(y))
        body.angle = float(heading)
        shapes = []
        for x0, y0, x1, y1 in (g.hull, *g.scoop_arms):
            shape = pymunk.Poly(body, [(x0, y0), (x1, y0), (x1, y1), (x0, y1)])
            shape.density = r.density
            shape.friction = r.friction
            shape.elasticity = 0.0
            shape.filter = pymunk.ShapeFilter(categories=CAT_ROBOT)
            shapes.append(shape)
        self.space.add(body, *shapes)
        return body

    def _settling_force(self, body: pymunk.Body, speed: float) -> float:
        """Force whose settled speed under the damping is ``speed``: v = v*k + h*F/m."""
        return body.mass * speed * (1.0 - self._lin_keep) / self.engine_dt

    def _settling_torque(self, body: pymunk.Body, rate: float) -> float:
        return body.moment * rate * (1.0 - self._ang_keep) / self.engine_dt

    def _angular_correction(self, body: pymunk.Body, gravity: tuple[float, float],
                            damping: float, dt: float) -> None:
        pymunk.Body.update_velocity(body, gravity, damping, dt)
        body.angular_velocity *= self._ang_keep / self._lin_keep

    # ---- stepping ------------------------------------------------------------
    def set_drive(self, commands: np.ndarray | Sequence[tuple[float, float]]) -> None:
        """Commands (N, 2): forward and turn, clipped to [-1, 1], held until changed.

        The force and torque per robot are computed here as plain floats, once per command
        rather than per step (a list of pairs is taken as it is: numpy would cost more than
        the arithmetic for a few robots)."""
        rows = commands.tolist() if isinstance(commands, np.ndarray) else commands
        self._pushes = [(b, _clip(float(f)) * fm, _clip(float(t)) * tm) for b, (f, t), fm, tm
                        in zip(self.robots, rows, self.max_force, self.max_torque,
                               strict=True)]

    def step(self) -> None:
        """One physics step of ``dt`` with the current drive commands."""
        for _ in range(self.engine_substeps):
            for body, force, torque in self._pushes:  # Chipmunk clears forces every step
                if force != 0.0:
                    body.apply_force_at_local_point((force, 0.0), (0.0, 0.0))
                body.torque = torque
            self.space.step(self.engine_dt)

    # ---- reading -------------------------------------------------------------
    def snapshot(self, step: int) -> WorldState:
        """Positions and headings as plain arrays (fresh), read in one ``pymunk.batch`` call
        (instead of three attribute reads per body) and gathered in one compiled call."""
        buf = self._batch
        buf.clear()
        pbatch.get_space_bodies(self.space, _POSE, buf)
        table = np.frombuffer(buf.float_buf(), dtype=np.float64)
        puck_xy, robot_xy, heading, ok = gather_poses(
            np.frombuffer(buf.int_buf(), dtype=np.uintp),
            table.reshape(-1, _POSE_LAYOUT.float_stride), _POS_COL, _ANGLE_COL,
            self._our_ids, len(self.pucks))
        if not ok:
            raise RuntimeError("pymunk.batch did not list every body of this world")
        return WorldState(step, puck_xy, self.puck_colour.copy(), robot_xy, heading,
                          self.colours)

    def snapshot_slow(self, step: int) -> WorldState:
        """The same snapshot read body by body: the oracle of ``snapshot``."""
        pucks = np.array([tuple(b.position) for b in self.pucks], dtype=float).reshape(-1, 2)
        rob = np.array([(b.position.x, b.position.y, b.angle) for b in self.robots],
                       dtype=float).reshape(-1, 3)
        heading = np.mod(rob[:, 2] + math.pi, 2 * math.pi) - math.pi
        return WorldState(step, pucks, self.puck_colour.copy(), rob[:, :2].copy(), heading,
                          self.colours)

    def robot_velocities(self) -> np.ndarray:
        """(N, 3): forward speed along the heading, sideways speed, turn rate."""
        out = np.zeros((len(self.robots), 3))
        for i, b in enumerate(self.robots):
            c, s = math.cos(b.angle), math.sin(b.angle)
            vx, vy = b.velocity
            out[i] = (vx * c + vy * s, -vx * s + vy * c, b.angular_velocity)
        return out


def held_pucks(state: WorldState, geometry: RobotGeometry) -> list[list[int]]:
    """Physics truth: for each robot, the indices of pucks whose centre sits in its scoop."""
    out: list[list[int]] = []
    for (x, y), h in zip(state.robot_xy, state.robot_heading, strict=True):
        d = state.puck_xy - (x, y)
        c, s = math.cos(h), math.sin(h)
        lx = d[:, 0] * c + d[:, 1] * s
        ly = -d[:, 0] * s + d[:, 1] * c
        inside = ((lx >= geometry.front) & (lx <= geometry.front + geometry.scoop_depth)
                  & (np.abs(ly) <= geometry.scoop_opening / 2))
        out.append([int(i) for i in np.flatnonzero(inside)])
    return out
