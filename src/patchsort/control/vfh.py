"""VFH+ obstacle avoidance over a robot's local map, and the code's steering commands.

The authors' later code (PuckSwarm) steers its BHD, ProbSeek and Cache Consensus
controllers with VFH+ (Ulrich and Borenstein 1998) as src/localmap/VFHPlus.java implements
it, over the occupancy grid of one camera frame (``patchsort.localmap``). The stages, with
the paper's equations the code names:

1. primary histogram (eqs. 1, 2, 4, 6): each obstacle cell at distance d marks the sectors
   of its bearing enlarged by asin(safety_gamma / d), with magnitude max(0, 1 - d^2 / R^2);
   a sector keeps the *largest* magnitude (the code's bounded variant of the paper's sum);
2. binary histogram with hysteresis (eq. 7): blocked above ``tau_hi``, free below
   ``tau_lo``, otherwise the last step's value;
3. masked histogram (eqs. 8-11): the turning circles (radius ``turn_radius``, centres
   ``turn_centre_back`` behind the camera) widened by ``safety_mask`` limit the reachable
   bearings left and right of the nearest obstacle cells inside them;
4. candidate directions (eqs. 12-16): a narrow opening (< ``s_max`` sectors) gives its
   centre, a wide one its two borders moved ``s_max / 2`` inwards and the target if inside;
   the cheapest by ``mu_target |c - target| + mu_ahead |c| + mu_last |c - last|`` wins.

Sectors run from +90 degrees (index 0, left) to -90 degrees (right), the middle one
straight ahead. The code truncates ``(90 deg - angle) / alpha`` to an index; we add 1e-9
first so that a sector's own angle maps back to it (in floats the code's round trip drops
some sectors by one), and take asin(1) = 90 degrees for a cell nearer than the safety
distance (the code's NaN there marks sectors 0 and 1 only; no such cell is in our map).

``movement_command`` and ``steer_to`` are MovementCommand.java and MovementUtils.applyVFH:
the drive command ``(forward, turn)`` in [-1, 1] (fractions of the code's MAX_FORWARDS and
MAX_TORQUE) for a desired turn angle. This module reads only ``LocalMap`` data (no camera).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field, fields
from typing import Any

import numba as nb
import numpy as np

from patchsort.config import Config, VFHConfig
from patchsort.localmap import NOTHING, PUCK0, LocalMap, MapGrid

Command = tuple[float, float]
START_ANGLE = math.pi / 2  # VFHPlus.START_ANGLE; STOP_ANGLE = -START_ANGLE
_EPS = 1e-9


def _code(name: str) -> Any:
    """The default of ``controller.vfh.<name>``: the code's VFH+ constant, written once, in
    ``VFHConfig`` (config.py), where each field cites its line of VFHPlus.java."""
    return VFHConfig.model_fields[name].default


@dataclass(frozen=True)
class VFHParams:
    """VFH+ constants (defaults: the code's, taken from ``VFHConfig``, the config section
    ``controller.vfh``, so the numbers live in one place; see the config reference).

    A frozen dataclass rather than the config section itself: it is hashable, so the
    per-grid tables of ``cell_tables`` are cached by it, and it carries ``goal_directed``,
    which the config does not offer.

    Attributes:
        sectors: N, odd (``VFHPlus.N = 72 + 1``).
        magnitude_range: distance where a cell's magnitude reaches 0, cm (1 / sqrt(B),
            ``B = 1 / MAX_SENSED_DISTANCE_SQD``).
        safety_gamma: enlargement radius, cm (``SAFETY_DISTANCE_GAMMA``).
        safety_mask: turning-circle clearance, cm (``SAFETY_DISTANCE_MASK``).
        tau_lo, tau_hi: binary thresholds (``TAU_LO``, ``TAU_HI``).
        s_max: wide-opening width, sectors (``S_MAX``).
        mu_target, mu_ahead, mu_last: cost weights (``MU_1``, ``MU_2``, ``MU_3``).
        goal_directed: the target joins candidates and cost (``goalDirected``; every code
            controller builds a goal-directed VFHPlus, so the config does not offer it;
            False takes MU_1 = 0 and adds straight ahead and the last sector instead).
        turn_radius, turn_centre_back: turning circles, cm (``computeMasked``).
    """

    sectors: int = _code("sectors")  # VFHPlus.N
    magnitude_range: float = _code("magnitude_range")  # VFHPlus.MAX_SENSED_DISTANCE_SQD
    safety_gamma: float = _code("safety_gamma")  # VFHPlus.SAFETY_DISTANCE_GAMMA
    safety_mask: float = _code("safety_mask")  # VFHPlus.SAFETY_DISTANCE_MASK
    tau_lo: float = _code("tau_lo")  # VFHPlus.TAU_LO
    tau_hi: float = _code("tau_hi")  # VFHPlus.TAU_HI
    s_max: int = _code("s_max")  # VFHPlus.S_MAX
    mu_target: float = _code("mu_target")  # VFHPlus.MU_1
    mu_ahead: float = _code("mu_ahead")  # VFHPlus.MU_2
    mu_last: float = _code("mu_last")  # VFHPlus.MU_3
    goal_directed: bool = True  # new VFHPlus(localMap, true), in every code controller
    turn_radius: float = _code("turn_radius")  # VFHPlus.computeMasked
    turn_centre_back: float = _code("turn_centre_back")  # VFHPlus.computeMasked

    @classmethod
    def from_config(cls, config: Config) -> VFHParams:
        """The parameters of ``config.controller.vfh``: every field the two share (all but
        ``goal_directed``; the section's map extent and cell size are the local map's)."""
        v = config.controller.vfh
        return cls(**{f.name: getattr(v, f.name) for f in fields(cls)
                      if f.name in VFHConfig.model_fields})

    @property
    def alpha(self) -> float:
        """Sector width, rad (``ALPHA``)."""
        return 2.0 * START_ANGLE / (self.sectors - 1)

    def angle(self, k: int) -> float:
        """Bearing of sector ``k``, rad (``indexToAngle``)."""
        return START_ANGLE - k * self.alpha

    def index(self, angle: float) -> int:
        """Sector of a bearing, truncated toward zero as the code's ``(int)`` cast
        (``angleToIndex``; may lie outside 0..N-1)."""
        return int(math.trunc((START_ANGLE - angle) / self.alpha + _EPS))

    def indices(self, angles: np.ndarray) -> np.ndarray:
        """``index`` of an array of bearings."""
        return np.trunc((START_ANGLE - angles) / self.alpha + _EPS).astype(np.int64)


@dataclass
class VFHMemory:
    """What VFH+ keeps between steps: the binary histogram (hysteresis) and the last
    chosen sector (the ``mu_last`` cost). ``reset`` is ``VFHPlus.reset``."""

    binary: np.ndarray | None = None
    last_turn: float = 0.0
    last_sector: int | None = None

    def reset(self) -> None:
        self.binary = None
        self.last_turn = 0.0
        self.last_sector = None


@functools.lru_cache(maxsize=32)
def cell_tables(grid: MapGrid, params: VFHParams) -> tuple[np.ndarray, ...]:
    """Per cell of ``grid`` (flat), what VFH+ precomputes (``initDataStructures``): first
    and last sector of the enlarged cell (eqs. 4, 6; unclipped), magnitude (eq. 2, A = 1),
    bearing (eq. 1), and whether the cell lies in the left / right widened turning circle
    on that side (the conditions of eqs. 10a, 10b)."""
    x, y = grid.x.ravel(), grid.y.ravel()
    d2 = x * x + y * y
    base = np.maximum(0.0, 1.0 - d2 / params.magnitude_range**2)
    beta = np.arctan2(y, x)
    with np.errstate(divide="ignore"):
        gamma = np.arcsin(np.minimum(1.0, params.safety_gamma / np.sqrt(d2)))
    start = params.indices(beta + gamma)
    stop = params.indices(beta - gamma) + 1
    cx, cy = -params.turn_centre_back, params.turn_radius
    r2 = (params.turn_radius + params.safety_mask) ** 2
    left = (beta > 0) & (beta < START_ANGLE) & ((x - cx) ** 2 + (y - cy) ** 2 < r2)
    right = (beta < 0) & (beta > -START_ANGLE) & ((x - cx) ** 2 + (y + cy) ** 2 < r2)
    return start, stop, base, beta, left, right


@nb.njit(cache=True, nogil=True)
def _scan(occ: np.ndarray, ignore_pucks: bool, start: np.ndarray, stop: np.ndarray,
          base: np.ndarray, beta: np.ndarray, in_left: np.ndarray, in_right: np.ndarray,
          hist: np.ndarray) -> tuple[float, float]:
    """One pass over the obstacle cells: the primary histogram into ``hist`` (zeroed by
    the caller) and the (left, right) turn limits."""
    n = hist.shape[0]
    left, right = START_ANGLE, -START_ANGLE
    for c in range(occ.shape[0]):
        v = occ[c]
        if v == NOTHING or (ignore_pucks and v >= PUCK0):
            continue
        b = base[c]
        for k in range(max(start[c], 0), min(stop[c], n - 1) + 1):
            if b > hist[k]:
                hist[k] = b
        if in_left[c] and beta[c] < left:
            left = beta[c]
        if in_right[c] and beta[c] > right:
            right = beta[c]
    return left, right


def histogram_and_limits(local_map: LocalMap, params: VFHParams,
                         ignore_pucks: bool = False) -> tuple[np.ndarray, tuple[float, float]]:
    """The primary histogram (N,) and the (left, right) turn limits of a map."""
    hist = np.zeros(params.sectors)
    occ = np.ascontiguousarray(local_map.occupancy).reshape(-1)
    start, stop, base, beta, in_left, in_right = cell_tables(local_map.grid, params)
    limits = _scan(occ, ignore_pucks, start, stop, base, beta, in_left, in_right, hist)
    return hist, (float(limits[0]), float(limits[1]))


def primary_histogram(local_map: LocalMap, params: VFHParams,
                      ignore_pucks: bool = False) -> np.ndarray:
    """(N,) the largest magnitude of the enlarged obstacle cells over each sector."""
    return histogram_and_limits(local_map, params, ignore_pucks)[0]


def binary_histogram(primary: np.ndarray, params: VFHParams,
                     previous: np.ndarray | None = None) -> np.ndarray:
    """(N,) 1 blocked, 0 free; between the thresholds the previous value (eq. 7)."""
    last = np.zeros_like(primary) if previous is None else previous
    return np.where(primary > params.tau_hi, 1.0, np.where(primary < params.tau_lo, 0.0, last))


def turn_limits(local_map: LocalMap, params: VFHParams,
                ignore_pucks: bool = False) -> tuple[float, float]:
    """(left, right) limit bearings: the nearest-to-ahead obstacle bearing on each side
    among cells inside the widened turning circle of that side (eqs. 10a, 10b)."""
    return histogram_and_limits(local_map, params, ignore_pucks)[1]


def masked_histogram(binary: np.ndarray, limits: tuple[float, float],
                     params: VFHParams) -> np.ndarray:
    """(N,) blocked sectors: blocked in ``binary`` or beyond a turn limit (eq. 11)."""
    left, right = limits
    angles = START_ANGLE - np.arange(params.sectors) * params.alpha
    return np.where((binary == 1) | (angles > left) | (angles < right), 1.0, 0.0)


def openings(masked: np.ndarray) -> list[tuple[int, int]]:
    """(left, right) sector indices of every run of free sectors, left to right."""
    out = []
    start = None
    for k, v in enumerate(masked.tolist()):
        if v == 0 and start is None:
            start = k
        elif v != 0 and start is not None:
            out.append((start, k - 1))
            start = None
    if start is not None:
        out.append((start, len(masked) - 1))
    return out


def candidates(gaps: list[tuple[int, int]], target: int, last: int,
               params: VFHParams) -> list[int]:
    """Candidate sectors of the openings, in the code's order (``addCandidateDirs``)."""
    zero = params.index(0.0)
    out = []
    for left, right in gaps:
        if right - left + 1 < params.s_max:
            out.append((left + right) // 2)
            continue
        out += [left + params.s_max // 2, right - params.s_max // 2]
        if params.goal_directed:
            if left <= target <= right:
                out.append(target)
        else:
            if left <= zero <= right:
                out.append(zero)
            if last != zero and left <= last <= right:
                out.append(last)
    return out


@nb.njit(cache=True, nogil=True)
def angular_difference(a: float, b: float) -> float:
    """|a - b| wrapped to [0, pi] (``AngleUtils.getAngularDifference``)."""
    d = abs(a - b) % (2.0 * math.pi)
    return 2.0 * math.pi - d if d > math.pi else d


def vfh_plus(local_map: LocalMap, target_bearing: float, params: VFHParams,
             memory: VFHMemory | None = None, ignore_pucks: bool = False) -> float | None:
    """The steering bearing VFH+ chooses toward ``target_bearing`` (rad, + left), or None
    when no direction is free (``VFHPlus.computeTurnAngle``).

    Args:
        local_map: this frame's map.
        target_bearing: desired direction relative to the heading, rad.
        params: the constants.
        memory: kept between calls of one robot (hysteresis, last choice); updated in
            place. None: a fresh memory (no history).
        ignore_pucks: pucks are no obstacles.
    """
    best = _choose(local_map, target_bearing, params, memory, ignore_pucks, False)
    return None if best is None else best[1]


def check_target(local_map: LocalMap, target_bearing: float, params: VFHParams,
                 memory: VFHMemory | None = None,
                 ignore_pucks: bool = False) -> tuple[bool, float] | None:
    """(target free, bearing): the target's own sector if it is a candidate, else the
    cheapest (``VFHPlus.checkTargetAngle``); None when no direction is free."""
    best = _choose(local_map, target_bearing, params, memory, ignore_pucks, True)
    return None if best is None else (best[0], best[1])


def _choose(local_map: LocalMap, target: float, params: VFHParams,
            memory: VFHMemory | None, ignore_pucks: bool,
            prefer_target: bool) -> tuple[bool, float] | None:
    """Stages 1-4 for one frame; the memory is updated as the code's fields are."""
    mem = VFHMemory() if memory is None else memory
    primary, (left, right) = histogram_and_limits(local_map, params, ignore_pucks)
    if mem.binary is None:
        mem.binary = np.zeros(params.sectors)
    zero = params.index(0.0)
    last = zero if mem.last_sector is None else mem.last_sector
    mu1 = params.mu_target if params.goal_directed else 0.0
    best, hit = _decide(primary, mem.binary, left, right, params.alpha, params.tau_lo,
                        params.tau_hi, params.s_max, mu1, params.mu_ahead, params.mu_last,
                        params.goal_directed, target, params.index(target), last,
                        mem.last_turn, prefer_target, zero)
    if best < 0:
        return None
    mem.last_sector = int(best)
    mem.last_turn = params.angle(mem.last_sector)
    return bool(hit), mem.last_turn


@nb.njit(cache=True, nogil=True)
def _decide(hist: np.ndarray, binary: np.ndarray, left: float, right: float, alpha: float,
            tau_lo: float, tau_hi: float, s_max: int, mu1: float, mu2: float, mu3: float,
            goal: bool, target: float, t: int, last: int, last_turn: float,
            prefer_target: bool, zero: int) -> tuple[int, bool]:
    """Stages 2-4 compiled (``binary_histogram`` in place, ``masked_histogram``,
    ``openings``, ``candidates`` and the cost, as the plain functions above do them):
    the chosen sector (-1: none free) and whether it is the target's own."""
    n = hist.shape[0]
    masked = np.empty(n, dtype=np.bool_)
    for k in range(n):
        if hist[k] > tau_hi:
            binary[k] = 1.0
        elif hist[k] < tau_lo:
            binary[k] = 0.0
        a = START_ANGLE - k * alpha
        masked[k] = binary[k] == 1.0 or a > left or a < right
    dirs = np.empty(3 * n, dtype=np.int64)
    nd = 0
    k = 0
    while k < n:
        if masked[k]:
            k += 1
            continue
        lo = k
        while k < n and not masked[k]:
            k += 1
        hi = k - 1
        if hi - lo + 1 < s_max:
            dirs[nd] = (lo + hi) // 2
            nd += 1
            continue
        dirs[nd], dirs[nd + 1] = lo + s_max // 2, hi - s_max // 2
        nd += 2
        if goal:
            if lo <= t <= hi:
                dirs[nd] = t
                nd += 1
        else:
            if lo <= zero <= hi:
                dirs[nd] = zero
                nd += 1
            if last != zero and lo <= last <= hi:
                dirs[nd] = last
                nd += 1
    if nd == 0:
        return -1, False
    if prefer_target:
        for i in range(nd):
            if dirs[i] == t:
                return t, True
    best, best_cost = dirs[0], math.inf
    for i in range(nd):
        a = START_ANGLE - dirs[i] * alpha
        cost = (mu1 * angular_difference(a, target) + mu2 * abs(a)
                + mu3 * angular_difference(a, last_turn))
        if cost < best_cost:  # the first cheapest, as the code's strict <
            best, best_cost = dirs[i], cost
    return best, False


@dataclass
class VFHPlus:
    """One robot's VFH+ (parameters and memory), as a controller holds ``VFHPlus``."""

    params: VFHParams = field(default_factory=VFHParams)
    memory: VFHMemory = field(default_factory=VFHMemory)

    def compute_turn_angle(self, local_map: LocalMap, target_bearing: float,
                           ignore_pucks: bool = False) -> float | None:
        """See ``vfh_plus``."""
        return vfh_plus(local_map, target_bearing, self.params, self.memory, ignore_pucks)

    def check_target_angle(self, local_map: LocalMap, target_bearing: float,
                           ignore_pucks: bool = False) -> tuple[bool, float] | None:
        """See ``check_target``."""
        return check_target(local_map, target_bearing, self.params, self.memory,
                            ignore_pucks)

    def steer(self, local_map: LocalMap, target_bearing: float,
              ignore_pucks: bool = False) -> Command:
        """The drive command toward ``target_bearing`` around obstacles
        (``MovementUtils.applyVFH``)."""
        bearing = self.compute_turn_angle(local_map, target_bearing, ignore_pucks)
        return steer_to(bearing, local_map.freer_side())

    def reset(self) -> None:
        self.memory.reset()


def _sat(x: float, lo: float, hi: float) -> float:
    return lo if x <= lo else hi if x >= hi else x


def speed_scale(turn_angle: float) -> float:
    """Forward scale of a desired turn, in [0.25, 1] (``MovementUtils.getSpeedScale``:
    Durham and Bullo's eq. 15, never zero so that VFH+ does not oscillate)."""
    return _sat((math.pi / 4 - abs(turn_angle)) / (math.pi / 4), 0.25, 1.0)


def torque_scale(turn_angle: float) -> float:
    """Turn command of a desired turn, in [-1, 1] (``getTorqueScale``, K = 2)."""
    return _sat(2.0 * turn_angle / (0.5 * math.pi), -1.0, 1.0)


def movement_command(forward_speed: float, turn_angle: float) -> Command:
    """``MovementCommand(forwardSpeed, turnAngle)`` as our (forward, turn) command."""
    return (forward_speed * speed_scale(turn_angle), torque_scale(turn_angle))


def steer_to(bearing: float | None, freer_side: int = 1) -> Command:
    """The command ``applyVFH`` gives for VFH+'s answer: ``MovementCommand(1, pi/2 *
    bearing)`` (the code scales the bearing by pi/2), or when blocked a slow turn toward
    the freer side, ``MovementCommand(0.5, pi/2 * freer_side)``."""
    if bearing is None:
        return movement_command(0.5, 0.5 * math.pi * freer_side)
    return movement_command(1.0, 0.5 * math.pi * bearing)
