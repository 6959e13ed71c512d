"""The physical world on pymunk (Chipmunk2D): table rim, pucks and robots with grippers.

This is the only module that imports the physics engine. The authors' simulator used JBox2D
2.1.2.2 (BOTSlab/PuckSwarm, ivy.xml), whose floor friction is damping applied after the
forces of each step as ``v <- v * clamp(1 - dt * c, 0, 1)`` (later Box2D versions use
``v / (1 + dt * c)``; ``physics.damping_law`` picks either). Chipmunk computes
``v <- v * damping**dt + dt * F / m``; with ``damping**dt`` equal to the law's factor and
the drive force scaled so that full command settles at the configured speed, the two are
the same recurrence, so the conversion is exact, not a fit.

The code steps JBox2D once per physics step (1/14 s) with 100 position iterations, which
keeps pushed pucks from overlapping. Chipmunk resolves penetration with bias velocities
instead; ``collision_bias`` and ``collision_slop`` set how hard, and ``engine_substeps``
splits a physics step into several Chipmunk steps, the damping and the drive's impulse all
in the first, so the velocity recurrence per physics step is still the law's. The contact
study (docs/fidelity/physics.md) found two Chipmunk steps the fewest that keep overlap at
or below the previous default. Chipmunk integrates positions before velocities, so a body
answers a command one Chipmunk step later than in JBox2D (a robot coasts that much
farther).

Sleeping is off by default, as in the code (``new World(gravity, false)`` and
``allowSleep = false`` on every body); ``sleep_time > 0`` lets idle bodies sleep, a speed
option that changes trajectories.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import numpy as np
import pymunk
import pymunk.batch as pbatch
from pymunk.batch import lib as _cp  # Chipmunk's C functions, as pymunk's wrappers call them

from patchsort.config import Config
from patchsort.world.arena import StartPositions, rim_polyline
from patchsort.world.bodies import RobotGeometry
from patchsort.world.gather import gather_poses
from patchsort.world.state import WorldState

WALL_RADIUS = 2.0  # half-thickness of the rim segments, cm: far thicker than a step's travel
ARC_RADIUS = 0.05  # cm: the pocket's arc is thin edges in the code; a hair here
CAT_WALL, CAT_PUCK, CAT_ROBOT, CAT_BOW = 0b0001, 0b0010, 0b0100, 0b1000
# the code's collision filters: pucks pass the bow, which stops walls, robots and bows
PUCK_MASK = CAT_WALL | CAT_PUCK | CAT_ROBOT
BOW_MASK = CAT_WALL | CAT_ROBOT | CAT_BOW
_POSE = pbatch.BodyFields.BODY_ID | pbatch.BodyFields.POSITION | pbatch.BodyFields.ANGLE
_POSE_LAYOUT = pbatch.get_body_layout(_POSE)
_ORIGIN = (0.0, 0.0)
_POS_COL = _POSE_LAYOUT[pbatch.BodyFields.POSITION][0]
_ANGLE_COL = _POSE_LAYOUT[pbatch.BodyFields.ANGLE][0]
_POSE_STRIDE = _POSE_LAYOUT.float_stride  # a computed property: read once, not every step


def _clip(x: float) -> float:
    """x clipped to [-1, 1] as ``numpy.clip`` does (NaN passes through)."""
    return -1.0 if x < -1.0 else 1.0 if x > 1.0 else x


def damping_factor(c: float, dt: float, law: str = "jbox2d_2_1") -> float:
    """Velocity kept after one physics step of damping ``c``.

    ``jbox2d_2_1``: ``clamp(1 - dt * c, 0, 1)`` (JBox2D 2.1.2's Island.solve), 0.286 for
    c = 10 and dt = 1/14; ``box2d``: ``1 / (1 + dt * c)`` (Box2D 2.2 on), 0.583.
    """
    if law == "box2d":
        return 1.0 / (1.0 + dt * c)
    return min(1.0, max(0.0, 1.0 - dt * c))


class PhysicsWorld:
    """Owns the pymunk space; takes drive commands in, hands ``WorldState`` snapshots out.

    The ``World`` protocol (``world/protocol.py``) is what the simulation uses. The bodies
    stay private: tests and studies read them through ``robot_poses``, ``robot_velocities``,
    ``sleeping``, ``body_count`` and ``engine_order``, so no module outside world/ needs
    pymunk.
    """

    def __init__(self, config: Config, layout: StartPositions) -> None:
        self.config = config
        self.geometry = RobotGeometry.from_config(config)
        ph = config.physics
        self.dt = ph.dt
        self.engine_substeps = ph.engine_substeps
        self.engine_dt = ph.dt / ph.engine_substeps
        self._space = pymunk.Space()
        self._space.iterations = ph.iterations
        self._space.collision_bias = ph.collision_bias
        self._space.collision_slop = ph.collision_slop
        if ph.broadphase == "hash":  # one index for the rim and one for the moving shapes
            self._space.use_spatial_hash(ph.hash_cell, ph.hash_cells)
        if ph.sleep_time > 0.0:  # resting pucks cost nothing until something touches them
            self._space.sleep_time_threshold = ph.sleep_time
            self._space.idle_speed_threshold = ph.sleep_speed
        # velocity kept per physics step; all of it (and all the drive's impulse) is applied
        # in the first Chipmunk step of each physics step, the others keep everything: the
        # velocity recurrence is the law's for any number of substeps, and a keep factor
        # below 0.5 lets resting velocities decay to exact zero, not to denormals
        lin = damping_factor(ph.linear_damping, ph.dt, ph.damping_law)
        ang = damping_factor(ph.angular_damping, ph.dt, ph.damping_law)
        self._lin_keep, self._ang_keep = lin, ang
        self._damping = lin ** (1.0 / self.engine_dt)  # Chipmunk: keeps damping ** dt
        self._ang_ratio = self._ang_keep / self._lin_keep
        self._space.damping = self._damping
        self._add_walls()
        self._pucks = [self._add_puck(x, y) for x, y in layout.puck_xy]
        # read-only, and shared by every snapshot (colours never change in a trial; a
        # consumer that writes to a snapshot's colours fails instead of changing the world)
        self.puck_colour = np.asarray(layout.puck_colour, dtype=np.int64).copy()
        self.puck_colour.setflags(write=False)
        self._robots = [self._add_robot(x, y, h) for x, y, h in layout.robots]
        self.colours = tuple(config.pucks.colours)
        # Chipmunk damps linear and angular velocity alike; a differing angular damping is
        # applied as a correction factor in a velocity callback (slower, so only if needed).
        if ang != lin:
            for body in self._pucks + self._robots:
                body.velocity_func = self._angular_correction
        self._batch = pbatch.Buffer()
        # body ids, pucks then robots: how snapshot rows are matched to our bodies
        self._our_ids = np.array([b.id for b in self._pucks + self._robots], dtype=np.uintp)
        self.max_force = [self._settling_force(b, config.robots.max_speed)
                          for b in self._robots]
        self.max_torque = [self._settling_torque(b, config.robots.max_turn_rate)
                           for b in self._robots]
        # the C handles ``step`` calls directly: pymunk's Python wrappers (Space.step's
        # bookkeeping, Body's checked attribute setter) cost more than the calls themselves
        self._c_space = self._space._space
        self._c_robots = [b._body for b in self._robots]
        self._checked = False  # the first step goes through Space.step (its body checks)
        self.set_drive(np.zeros((len(self._robots), 2)))

    # ---- construction --------------------------------------------------------
    def _add_walls(self) -> None:
        t = self.config.table
        pts = rim_polyline(t, offset=WALL_RADIUS)
        body = self._space.static_body
        for a, b in zip(pts[:-1], pts[1:], strict=True):
            seg = pymunk.Segment(body, (a[0], a[1]), (b[0], b[1]), WALL_RADIUS)
            seg.friction = t.wall_friction
            seg.elasticity = t.wall_restitution
            seg.filter = pymunk.ShapeFilter(categories=CAT_WALL)
            self._space.add(seg)

    def _add_puck(self, x: float, y: float) -> pymunk.Body:
        p = self.config.pucks
        body = pymunk.Body()
        body.position = (float(x), float(y))
        shape = pymunk.Circle(body, p.radius)
        shape.density = p.density
        shape.friction = p.friction
        shape.elasticity = p.restitution
        shape.filter = pymunk.ShapeFilter(categories=CAT_PUCK, mask=PUCK_MASK)
        self._space.add(body, shape)
        return body

    def _add_robot(self, x: float, y: float, heading: float) -> pymunk.Body:
        """The code's robot: hull, two shoulder wedges, the pocket's arc (edges, no mass in
        Box2D, so none here) and the bow disc (density 5 like the rest, as in the code)."""
        r, g = self.config.robots, self.geometry
        body = pymunk.Body()
        body.position = (float(x), float(y))
        body.angle = float(heading)
        x0, y0, x1, y1 = g.hull
        solid = [pymunk.Poly(body, [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]),
                 *(pymunk.Poly(body, pts) for pts in g.shoulders())]
        arc = g.arc_points()
        edges = [pymunk.Segment(body, a, b, ARC_RADIUS) for a, b in zip(arc[:-1], arc[1:],
                                                                        strict=True)]
        bow = pymunk.Circle(body, g.gripper_radius, (g.gripper_centre, 0.0))
        for shape in (*solid, bow):
            shape.density = r.density
        for shape in (*solid, *edges, bow):
            shape.friction = r.friction
            shape.elasticity = 0.0
            shape.filter = pymunk.ShapeFilter(categories=CAT_ROBOT)
        bow.filter = pymunk.ShapeFilter(categories=CAT_BOW, mask=BOW_MASK)
        self._space.add(body, *solid, *edges, bow)
        return body

    def _settling_force(self, body: pymunk.Body, speed: float) -> float:
        """Force whose settled speed under the damping is ``speed``: over one physics step
        v <- v * k + dt * F / m (``step`` gives the whole impulse in the first substep)."""
        return body.mass * speed * (1.0 - self._lin_keep) / self.dt

    def _settling_torque(self, body: pymunk.Body, rate: float) -> float:
        return body.moment * rate * (1.0 - self._ang_keep) / self.dt

    def _angular_correction(self, body: pymunk.Body, gravity: tuple[float, float],
                            damping: float, dt: float) -> None:
        # correct the damping before Chipmunk adds the torque's push, which it must not scale
        body.angular_velocity *= self._ang_ratio
        pymunk.Body.update_velocity(body, gravity, damping, dt)

    # ---- stepping ------------------------------------------------------------
    def set_drive(self, commands: np.ndarray | Sequence[tuple[float, float]]) -> None:
        """Commands (N, 2): forward and turn, clipped to [-1, 1], held until changed.

        The force and torque per robot are computed here as plain floats, once per command
        rather than per step, already multiplied by ``engine_substeps`` (the whole impulse
        goes into the first Chipmunk step); a list of pairs is taken as it is: numpy would
        cost more than the arithmetic for a few robots."""
        rows = commands.tolist() if isinstance(commands, np.ndarray) else commands
        n = self.engine_substeps
        self._pushes = [(b, (_clip(float(f)) * fm * n, 0.0), _clip(float(t)) * tm * n)
                        for b, (f, t), fm, tm in zip(self._c_robots, rows, self.max_force,
                                                     self.max_torque, strict=True)]

    def step(self) -> None:
        """One physics step of ``dt`` with the current drive commands: ``engine_substeps``
        Chipmunk steps, the damping and the drive's whole impulse in the first (with the
        force calibrated to the settled speed, the same recurrence as JBox2D's force then
        damping), the others only resolving contacts, so a settled robot keeps its settled
        speed through every substep.

        Chipmunk is called directly (``_cp``), the calls pymunk's ``apply_force_at_local_point``,
        ``torque``, ``damping`` and ``Space.step`` make (``step_wrapped`` is the same step
        through them: the oracle); the first step goes through ``Space.step`` for its checks
        of the bodies' masses."""
        if not self._checked:
            self.step_wrapped()
            self._checked = True
            return
        self._push()
        self._engine_steps()

    def step_engine_timed(self) -> float:
        """``step``, returning the seconds spent in Chipmunk's steps alone (the engine's own
        cost, without the Python around it: ``patchsort bench``'s floor of physics)."""
        if not self._checked:
            PhysicsWorld.step(self)  # the class's: a bench may have replaced the instance's
            return 0.0
        self._push()
        t0 = time.perf_counter()
        self._engine_steps()
        return time.perf_counter() - t0

    def _push(self) -> None:
        """The drive's force and torque on every robot (Chipmunk clears them every step)."""
        for body, force, torque in self._pushes:
            if force[0] != 0.0:
                _cp.cpBodyApplyForceAtLocalPoint(body, force, _ORIGIN)
            _cp.cpBodySetTorque(body, torque)

    def _engine_steps(self) -> None:
        """The physics step's Chipmunk steps, the damping in the first only."""
        space, dt, n = self._c_space, self.engine_dt, self.engine_substeps
        if n == 1:
            _cp.cpSpaceStep(space, dt)
            return
        _cp.cpSpaceSetDamping(space, self._damping)
        self._ang_ratio = self._ang_keep / self._lin_keep
        _cp.cpSpaceStep(space, dt)
        _cp.cpSpaceSetDamping(space, 1.0)
        self._ang_ratio = 1.0
        for _ in range(n - 1):
            _cp.cpSpaceStep(space, dt)

    def step_wrapped(self) -> None:
        """``step`` through pymunk's Python API (its oracle; slower by the wrappers)."""
        for body, force, torque in zip(self._robots, (p[1] for p in self._pushes),
                                       (p[2] for p in self._pushes), strict=True):
            if force[0] != 0.0:
                body.apply_force_at_local_point(force, (0.0, 0.0))
            body.torque = torque
        n = self.engine_substeps
        if n == 1:
            self._space.step(self.engine_dt)
            return
        self._space.damping = self._damping
        self._ang_ratio = self._ang_keep / self._lin_keep
        self._space.step(self.engine_dt)
        self._space.damping = 1.0
        self._ang_ratio = 1.0
        for _ in range(n - 1):
            self._space.step(self.engine_dt)

    # ---- reading -------------------------------------------------------------
    def snapshot(self, step: int) -> WorldState:
        """Positions and headings as plain arrays (fresh; the colours are the world's own
        read-only array), read in one ``pymunk.batch`` call (instead of three attribute
        reads per body) and gathered in one compiled call."""
        buf = self._batch
        buf.clear()
        pbatch.get_space_bodies(self._space, _POSE, buf)
        table = np.frombuffer(buf.float_buf(), dtype=np.float64)
        puck_xy, robot_xy, heading, ok = gather_poses(
            np.frombuffer(buf.int_buf(), dtype=np.uintp),
            table.reshape(-1, _POSE_STRIDE), _POS_COL, _ANGLE_COL,
            self._our_ids, len(self._pucks))
        if not ok:
            raise RuntimeError("pymunk.batch did not list every body of this world")
        return WorldState(step, puck_xy, self.puck_colour, robot_xy, heading, self.colours)

    def snapshot_slow(self, step: int) -> WorldState:
        """The same snapshot read body by body: the oracle of ``snapshot``."""
        pucks = np.array([tuple(b.position) for b in self._pucks], dtype=float).reshape(-1, 2)
        rob = np.array([(b.position.x, b.position.y, b.angle) for b in self._robots],
                       dtype=float).reshape(-1, 3)
        heading = np.mod(rob[:, 2] + math.pi, 2 * math.pi) - math.pi
        return WorldState(step, pucks, self.puck_colour, rob[:, :2].copy(), heading,
                          self.colours)

    def robot_poses(self) -> np.ndarray:
        """(N, 3): x, y (cm) and the heading as the engine holds it (radians, not wrapped:
        turns accumulate, so a full spin reads as 2 pi more)."""
        return np.array([(b.position.x, b.position.y, b.angle) for b in self._robots],
                        dtype=float).reshape(-1, 3)

    def sleeping(self) -> tuple[np.ndarray, np.ndarray]:
        """Which pucks (P,) and robots (N,) the engine has put to sleep (``sleep_time``)."""
        return (np.array([b.is_sleeping for b in self._pucks], dtype=bool),
                np.array([b.is_sleeping for b in self._robots], dtype=bool))

    def body_count(self) -> int:
        """Moving bodies in the engine's space (pucks and robots; the rim is static)."""
        return len(self._space.bodies)

    def engine_order(self) -> np.ndarray:
        """Our body indices (pucks, then robots) in the order the engine lists its bodies,
        which changes as bodies sleep and wake (what ``snapshot``'s gather must follow); the
        engine's own static body is left out."""
        buf = pbatch.Buffer()
        pbatch.get_space_bodies(self._space, pbatch.BodyFields.BODY_ID, buf)
        ids = np.frombuffer(buf.int_buf(), dtype=np.uintp)
        index = {int(i): k for k, i in enumerate(self._our_ids)}
        return np.array([index[int(i)] for i in ids if int(i) in index], dtype=np.int64)

    def robot_velocities(self) -> np.ndarray:
        """(N, 3): forward speed along the heading, sideways speed, turn rate."""
        out = np.zeros((len(self._robots), 3))
        for i, b in enumerate(self._robots):
            c, s = math.cos(b.angle), math.sin(b.angle)
            vx, vy = b.velocity
            out[i] = (vx * c + vy * s, -vx * s + vy * c, b.angular_velocity)
        return out


def held_pucks(state: WorldState, geometry: RobotGeometry) -> list[list[int]]:
    """Physics truth: for each robot, the indices of pucks whose centre sits in its pocket
    (``RobotGeometry.holds``: inside the pocket's circle)."""
    out: list[list[int]] = []
    for (x, y), h in zip(state.robot_xy, state.robot_heading, strict=True):
        c, s = math.cos(h), math.sin(h)
        centre = (x + c * geometry.gripper_centre, y + s * geometry.gripper_centre)
        d = np.hypot(state.puck_xy[:, 0] - centre[0], state.puck_xy[:, 1] - centre[1])
        out.append([int(i) for i in np.flatnonzero(d <= geometry.gripper_radius)])
    return out
