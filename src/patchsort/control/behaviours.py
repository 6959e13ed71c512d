"""The paper's behaviours (section II, table I; SPEC 3), one class each.

Every behaviour subclasses ``arbiter.Behaviour`` and is built per robot as
``cls(config, rng)``: it takes its constants from ``config.controller`` (the camera-derived
thresholds included, filled in by the simulation before it builds the controllers) and
draws only from ``rng``, the robot's own generator. It reads
nothing but the percepts the arbiter hands it, so the same classes could drive a robot whose
camera pipeline produced the same ``Percept``.

Commands are ``(forward, turn)`` in [-1, 1]; positive turn is to the left.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Literal

import numpy as np

from patchsort.config import Config, ConfigError
from patchsort.control.arbiter import Behaviour
from patchsort.control.base import Command, Counters
from patchsort.percept import NO_FACTS, Blob, Percept, SensorFacts

_UNSEEN = object()  # colour_seek: no carried state observed yet

#: colour_back_up's two cycles (paper II-A-2)
Cycle = Literal["deposit", "turning"]


def turn_per_step(config: Config, command: float = 1.0) -> float:
    """Radians turned in one control step at a turn ``command`` (settled rate x step time).

    At the defaults a full command turns 1.46 * 3/14, about 0.313 rad per step.
    """
    return command * config.robots.max_turn_rate * config.physics.substeps * config.physics.dt


def away_from_wall(percept: Percept, rng: np.random.Generator) -> float:
    """+1 (left) or -1 (right): the side with fewer wall-zone pixels; random on a tie (the
    code's colour-back-up turn; a draw is made only on a tie)."""
    side = _fewer_side(percept.wall_left, percept.wall_right)
    if side != 0.0:
        return side
    return 1.0 if rng.random() < 0.5 else -1.0


class _Timed(Behaviour):
    """Shared plumbing: a queue of planned commands; busy while commands remain."""

    name = "timed"

    def __init__(self) -> None:
        self._plan: deque[Command] = deque()

    @property
    def busy(self) -> bool:
        return bool(self._plan)


class Escape(_Timed):
    """*escape*: break deadlocks with other robots (paper II-A-1).

    Triggers with probability tau_e = k * p_r per step, p_r being the fraction of active
    pixels that show other robots; then holds one random (forward, turn) command, each
    uniform in [-max, max], for t_e steps. With no robot in view no draw is made.
    """

    name = "escape"
    blind = True  # while busy it replays its one random command

    def __init__(self, config: Config, rng: np.random.Generator) -> None:
        super().__init__()
        self.params = config.controller.escape
        self.rng = rng
        self.triggers = 0

    @property
    def counters(self) -> Counters:
        """Escape cycles begun (``escapes``: one per trigger)."""
        return Counters(escapes=self.triggers)

    def tau_e(self, percept: Percept) -> float:
        """The trigger probability of this frame, k * p_r."""
        return self.params.k * percept.robot_fraction

    def ready(self, percept: Percept) -> bool:
        tau = self.tau_e(percept)
        if tau <= 0.0 or self.rng.random() >= tau:
            return False
        p = self.params
        command = (float(self.rng.uniform(-p.max_forward, p.max_forward)),
                   float(self.rng.uniform(-p.max_turn, p.max_turn)))
        self._plan = deque([command] * p.duration)
        self.triggers += 1
        return True

    def act(self, percept: Percept) -> Command:
        return self._plan.popleft()


class ColourBackUp(_Timed):
    """*colour-back-up*: the proximal response to pucks in the backup zone BZ (paper II-A-2).

    With p_i the proportion of BZ pixels of colour i and c the carried colour:

    - more than one colour with p_i > 0: a heterogeneous cluster, not triggered (the robot
      drives on and breaks it up);
    - carrying c and p_c > tau_match: a *deposit cycle*: forward, back up (the puck, pushed
      but never held, stays at the cluster), then the random turn;
    - a colour i != c (or not carrying) with p_i > tau_no_match: a *turning cycle*: only the
      random turn, leaving the cluster intact.

    The random turn is on the spot by an angle uniform in [turn_min_deg, turn_max_deg], away
    from the wall zone's side with more wall if any wall is seen there, else to a random side.
    It is timed open loop (steps = angle / settled turn per step), so a robot pushing a puck
    turns somewhat less; it is a pure spin (``turn_forward`` 0, as in the code): the pocket
    keeps a carried puck.
    tau_match (one puck wholly in BZ exceeds it) and tau_no_match = 2 * tau_match (two pucks
    exceed it, one does not) are derived from the camera unless the config sets them; the
    simulation derives them before it builds the controllers and passes them in ``facts``
    (``SensorFacts``), so the behaviour never imports the camera (``match_thresholds``).
    """

    name = "colour_back_up"

    def __init__(self, config: Config, rng: np.random.Generator,
                 facts: SensorFacts = NO_FACTS) -> None:
        super().__init__()
        self.params = config.controller.colour_back_up
        self.rng = rng
        self.tau_match, self.tau_no_match = match_thresholds(config, facts)
        self._turn_rate = turn_per_step(config, self.params.turn)
        self._turn_pending = False
        #: "deposit" or "turning" while a cycle runs, else None
        self.cycle: Cycle | None = None
        self.deposits = 0
        self.turns = 0

    @property
    def counters(self) -> Counters:
        """Deposit and turning cycles begun (``deposits``, ``turns``)."""
        return Counters(deposits=self.deposits, turns=self.turns)

    @property
    def busy(self) -> bool:
        return bool(self._plan) or self._turn_pending

    @property
    def blind(self) -> bool:
        """Replaying planned steps; the turn's side is chosen from the frame it starts on."""
        return bool(self._plan)

    def classify(self, percept: Percept) -> Cycle | None:
        """Which cycle this frame triggers: "deposit", "turning" or None."""
        bz = np.asarray(percept.bz).tolist()  # a few colours: plain floats beat numpy here
        present = [i for i, p in enumerate(bz) if p > 0.0]
        if len(present) != 1:
            return None  # empty, or heterogeneous: drive on
        i = present[0]
        p_i = bz[i]
        if percept.carrying == i:
            return "deposit" if p_i > self.tau_match else None
        return "turning" if p_i > self.tau_no_match else None

    def ready(self, percept: Percept) -> bool:
        cycle = self.classify(percept)
        self.cycle = cycle
        if cycle is None:
            return False
        if cycle == "deposit":
            p = self.params
            self._plan = deque([(p.drive, 0.0)] * p.forward_steps
                               + [(-p.drive, 0.0)] * p.backup_steps)
            self.deposits += 1
        else:
            self.turns += 1
        self._turn_pending = True
        return True

    def act(self, percept: Percept) -> Command:
        if not self._plan and self._turn_pending:
            # the turn's side is chosen when it starts, from what the robot sees then
            self._plan = deque(self._turn_plan(percept))
            self._turn_pending = False
        command = self._plan.popleft()
        if not self.busy:
            self.cycle = None
        return command

    def _turn_plan(self, percept: Percept) -> list[Command]:
        p = self.params
        angle = math.radians(float(self.rng.uniform(p.turn_min_deg, p.turn_max_deg)))
        side = away_from_wall(percept, self.rng)  # no wall seen: a tie, so a random side
        steps = max(1, round(angle / self._turn_rate))
        return [(p.turn_forward, side * p.turn)] * steps


class SteerAway(_Timed):
    """*steer-away*: keep clear of walls and robots in the avoidance zones (paper II-A-3).

    Ready when one side of the wall zone holds more wall pixels than the other, or else
    one side of the robot zone more robot pixels; it turns toward the side with fewer at
    reduced forward speed, walls before robots. An exact tie between the sides does not
    trigger it (the paper is silent; the code's ``getTurnSign`` gives 0 then). On every
    trigger, with probability ``big_turn_probability``, it instead turns on the spot toward
    that same side, away from the obstacle (the code's BIG_TURN keeps the steering sign), for
    a random 0..``big_turn_max_steps`` steps (0: a turn of no length, so the robot steers as
    usual), which stops it tracing the rim for long; a pure spin (``big_turn_forward`` 0).
    """

    name = "steer_away"
    blind = True  # busy only during a big turn, which replays planned commands

    def __init__(self, config: Config, rng: np.random.Generator) -> None:
        super().__init__()
        self.params = config.controller.steer_away
        self.rng = rng
        self.triggers = 0
        self.big_turns = 0
        self._side = 0.0

    def ready(self, percept: Percept) -> bool:
        side = self.steer_side(percept)
        if side == 0.0:
            return False
        self.triggers += 1
        self._side = side
        p = self.params
        if self.rng.random() < p.big_turn_probability:
            self.big_turns += 1
            steps = int(self.rng.integers(0, p.big_turn_max_steps + 1))
            self._plan = deque([(p.big_turn_forward, side * p.turn)] * steps)
        return True

    @staticmethod
    def steer_side(percept: Percept) -> float:
        """+1 (left) or -1 (right) away from the obstacle: the wall zone's verdict if it
        has one, else the robot zone's; 0 when neither zone's sides differ."""
        wall = _fewer_side(percept.wall_left, percept.wall_right)
        return wall if wall != 0.0 else _fewer_side(percept.robot_left, percept.robot_right)

    def act(self, percept: Percept) -> Command:
        if self._plan:
            return self._plan.popleft()
        return (self.params.forward, self._side * self.params.turn)


class ColourSeek(Behaviour):
    """*colour-seek*: the distal response of SEEKER (paper II-C-1).

    Targets, among the blobs not within ``robot_filter_px`` of another robot, the smallest
    blob of any colour when unladen and the largest blob of the carried colour when laden
    (a laden robot's blobs are labelled above its gripper rows only: the code's crop). Sizes are
    ground areas, not pixel counts. Hysteresis: while the carried state is unchanged, a new
    target must lie within ``hysteresis_px`` of the last target's centre; if none does, the
    target is lost for this frame and the next frame chooses afresh. Steers with a turn
    proportional to the target's bearing, full at ``saturation_deg``, at ``forward`` speed.
    Ready whenever a target exists.
    """

    name = "colour_seek"

    def __init__(self, config: Config, rng: np.random.Generator,
                 facts: SensorFacts = NO_FACTS) -> None:
        self.params = config.controller.colour_seek
        # the config gives it in the paper camera's pixels; the camera's facts in its own
        self.hysteresis_px = (self.params.hysteresis_px if facts.hysteresis_px is None
                              else facts.hysteresis_px)
        self.rng = rng
        self.target: Blob | None = None
        self._carrying: object = _UNSEEN

    def candidates(self, percept: Percept) -> list[Blob]:
        """The blobs the rule may choose from: not near a robot, and of the carried colour
        when laden (a laden robot's vision labels blobs above its gripper rows only, as the
        code crops them, so the carried puck is not among them)."""
        c = percept.carrying
        blobs = [b for b in percept.blobs if not b.near_robot]
        if c is None:
            return blobs
        return [b for b in blobs if b.colour == c]

    def choose(self, percept: Percept) -> Blob | None:
        """This frame's target under the size rule and the hysteresis."""
        blobs = self.candidates(percept)
        if self.target is not None and percept.carrying == self._carrying:
            last = self.target
            limit = self.hysteresis_px
            blobs = [b for b in blobs if math.hypot(b.row - last.row, b.col - last.col)
                     <= limit]
        if not blobs:
            return None
        if percept.carrying is None:
            return min(blobs, key=lambda b: b.area)
        return max(blobs, key=lambda b: b.area)

    def ready(self, percept: Percept) -> bool:
        self.target = self.choose(percept)
        self._carrying = percept.carrying
        return self.target is not None

    def act(self, percept: Percept) -> Command:
        assert self.target is not None, "colour_seek acts only when ready"
        saturation = math.radians(self.params.saturation_deg)
        turn = max(-1.0, min(1.0, self.target.bearing / saturation))
        return (self.params.forward, turn)


class Straight(Behaviour):
    """*straight*: drive ahead; the default when no other behaviour is ready."""

    name = "straight"

    def __init__(self, config: Config, rng: np.random.Generator) -> None:
        self.forward = config.controller.straight_forward

    def ready(self, percept: Percept) -> bool:
        return True

    def act(self, percept: Percept) -> Command:
        return (self.forward, 0.0)


def match_thresholds(config: Config, facts: SensorFacts = NO_FACTS) -> tuple[float, float]:
    """(tau_match, tau_no_match): what the config sets, else what the camera derived.

    A tau_match the config sets wins, and tau_no_match is then 2 * tau_match unless set too
    (the paper's rule); with tau_match unset both come from ``facts`` (the camera's
    tau_no_match is 2 * tau_match capped at 1), except a tau_no_match the config sets.

    Raises:
        ConfigError: tau_match is neither set nor derived. The camera derives it, and
            behaviours do not import the camera: build controllers with the facts of
            ``patchsort.simulation.controller_facts(config)`` (``Simulation`` does).
    """
    p = config.controller.colour_back_up
    if p.tau_match is not None:
        tau, no_match = p.tau_match, 2.0 * p.tau_match
    elif facts.tau_match is not None:
        tau = facts.tau_match
        no_match = facts.tau_no_match if facts.tau_no_match is not None else min(1.0, 2.0 * tau)
    else:
        raise ConfigError("controller.colour_back_up.tau_match: not set and not derived; "
                          "build the controllers with patchsort.simulation.controller_facts"
                          "(config), which derives it from the camera, or set it")
    return tau, no_match if p.tau_no_match is None else p.tau_no_match


def _fewer_side(left: int, right: int) -> float:
    """+1 (turn left) if the right side has more, -1 if the left has, 0 on a tie."""
    return 1.0 if right > left else -1.0 if left > right else 0.0
