"""Which behaviour takes pucks out of clusters: episodes of control and the pucks they take.

An *episode* is a maximal run of consecutive control steps in which one behaviour kind is
in control of one robot. The kinds are the names controllers report as their ``behaviour``
(the paper's behaviours; the baselines' states, such as ``push`` or ``backup``), with
``colour_back_up`` split into its two cycles, ``deposit`` and ``turning``; a new cycle of a
timed behaviour (a new ``escape`` trigger, a new colour-back-up cycle) starts a new episode
even when the same behaviour was in control the step before, so one episode is one cycle.
What a controller exposes for this is its observer contract (``Controller.behaviour`` and
``Controller.counters``, ``control.base``), nothing else.

An episode *takes a puck out of a cluster* when at its end the robot holds a puck (physics
truth, ``held_pucks``: the puck's centre sits in the gripper pocket) that at its start it did not
hold and that was then a member of a cluster of at least two pucks of its colour (clusters
as the completion metric counts them). Pucks pushed out of a cluster without being held
are not counted: this attributes pick-ups, not shoves.

The classification (``pucks_taken``) is a pure function of cluster sizes and held sets, so
it is tested without physics; ``DamageTracker`` feeds it from a running ``Simulation``,
computing held sets and clusters only at episode boundaries.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from patchsort.config import Config
from patchsort.control.base import Controller, Counters
from patchsort.control.behaviours import ColourBackUp, Cycle, Escape
from patchsort.metrics import distance_clusters, grid_clusters, link_length
from patchsort.world.physics import held_pucks
from patchsort.world.state import WorldState

#: the episode kinds of the paper's controllers, in table order
KINDS = ("escape", "deposit", "turning", "steer_away", "colour_seek", "straight")
#: per timed behaviour, the counters that grow by one as a new cycle of it begins
CYCLE_COUNTS: dict[str, Callable[[Counters], tuple[int, ...]]] = {
    Escape.name: lambda c: (c.escapes,),
    ColourBackUp.name: lambda c: (c.deposits, c.turns),
}


# ---- pure classification -----------------------------------------------------------------
def pucks_taken(held_start: Collection[int], held_end: Collection[int],
                cluster_size_start: Sequence[int] | np.ndarray, min_size: int = 2
                ) -> tuple[int, ...]:
    """Pucks held at an episode's end that at its start were not held by the robot and sat
    in a cluster of at least ``min_size`` pucks (``cluster_size_start[p]``: size of puck
    p's cluster at the start), sorted."""
    return tuple(sorted(int(p) for p in held_end
                        if p not in held_start and cluster_size_start[p] >= min_size))


def puck_cluster_sizes(xy: np.ndarray, colour: np.ndarray, config: Config) -> np.ndarray:
    """Size of the cluster each puck belongs to, under the completion metric's rule
    (``metrics.rule``: grid cells of one diameter, or centre distance), per colour."""
    sizes = np.zeros(len(xy), dtype=np.int64)
    d = config.pucks.diameter
    corner = (-config.table.size_x / 2, -config.table.size_y / 2)
    for k in range(len(config.pucks.colours)):
        idx = np.flatnonzero(colour == k)
        if len(idx) == 0:
            continue
        pts = xy[idx]
        if config.metrics.rule == "grid":
            labels = grid_clusters(pts, d, corner)
        else:
            labels = distance_clusters(pts, link_length(config))
        sizes[idx] = np.bincount(labels)[labels]
    return sizes


# ---- episodes from a running simulation --------------------------------------------------
@dataclass(frozen=True)
class Episode:
    """One robot's episode: its kind, the steps of the states it began and ended at (it
    covers control steps start .. end - 1), and the cluster pucks it took."""

    robot: int
    kind: str
    start: int
    end: int
    taken: tuple[int, ...]

    @property
    def steps(self) -> int:
        return self.end - self.start


@dataclass
class KindTally:
    """Per episode kind: episodes, control steps in them, episodes that took a cluster
    puck, and pucks taken."""

    episodes: int = 0
    steps: int = 0
    took: int = 0
    pucks: int = 0

    @property
    def share(self) -> float:
        """Fraction of episodes that took a puck from a cluster (0 when none ran)."""
        return self.took / self.episodes if self.episodes else 0.0

    def add(self, other: KindTally) -> None:
        self.episodes += other.episodes
        self.steps += other.steps
        self.took += other.took
        self.pucks += other.pucks

    def to_json(self) -> dict[str, float]:
        return {"episodes": self.episodes, "steps": self.steps, "took": self.took,
                "share": self.share, "pucks": self.pucks}


def tally(episodes: Sequence[Episode]) -> dict[str, KindTally]:
    """Episodes counted per kind (the paper's kinds first, in ``KINDS`` order, then others)."""
    out: dict[str, KindTally] = {k: KindTally() for k in KINDS}
    for ep in episodes:
        t = out.setdefault(ep.kind, KindTally())
        t.episodes += 1
        t.steps += ep.steps
        t.took += bool(ep.taken)
        t.pucks += len(ep.taken)
    return out


class EpisodeTagger:
    """Names one robot's step: (kind, cycle number); a new tag means a new episode.

    Reads only the controller's observer contract: ``behaviour`` (the name in control after
    the last ``act``) and, for timed behaviours, ``counters`` (``escapes``; ``deposits`` and
    ``turns`` for colour_back_up; each +1 when a cycle starts). The cycle kind comes from
    which counter grew, because ``ColourBackUp.cycle`` is already None after a cycle's last
    step.
    """

    def __init__(self, controller: Controller) -> None:
        counters = controller.counters
        self._counts = {name: read(counters) for name, read in CYCLE_COUNTS.items()}
        self._cycle_kind: str = ColourBackUp.name  # a cycle's kind, once a counter grew

    def tag(self, controller: Controller) -> tuple[str, int]:
        """The tag of the step just taken by ``controller``."""
        name = controller.behaviour
        read = CYCLE_COUNTS.get(name)
        if read is None:
            return name, 0
        counts = read(controller.counters)
        old, self._counts[name] = self._counts[name], counts
        if name == ColourBackUp.name:
            if counts != old:
                kind: Cycle = "deposit" if counts[0] != old[0] else "turning"
                self._cycle_kind = kind
            return self._cycle_kind, sum(counts)
        return name, sum(counts)


@dataclass
class _Open:
    """An episode in progress: its tag, start step, and the facts of its start."""

    tag: tuple[str, int]
    start: int
    held: frozenset[int]
    sizes: np.ndarray


@dataclass
class _Facts:
    """What attribution needs of one state, computed when first asked."""

    state: WorldState
    held: list[frozenset[int]] | None = None
    sizes: np.ndarray | None = field(default=None)


class DamageTracker:
    """Records every robot's episodes of a ``Simulation`` from now on.

    Attach with ``sim.observers.append(tracker.observe)`` (called after every step), run,
    then ``finish()`` closes the episodes still open at the last state (they count as
    episodes ending there). Held sets and clusters are computed only at states where some
    robot's episode ends or begins.
    """

    def __init__(self, sim: Any, min_cluster: int = 2) -> None:
        self.sim = sim
        self.min_cluster = min_cluster
        self.geometry = sim.world.geometry
        self.episodes: list[Episode] = []
        self._taggers = [EpisodeTagger(c) for c in sim.controllers]
        self._open: list[_Open | None] = [None] * len(sim.controllers)
        self._before = _Facts(sim.state())

    def observe(self, sim: Any) -> None:
        """After a step: compare each robot's tag with its open episode's."""
        before = self._before
        for i, ctrl in enumerate(sim.controllers):
            tag = self._taggers[i].tag(ctrl)
            cur = self._open[i]
            if cur is not None and cur.tag == tag:
                continue
            if cur is not None:
                self._close(i, cur, before)
            self._open[i] = _Open(tag, before.state.step, self._held(before)[i],
                                  self._sizes(before))
        self._before = _Facts(sim.state())

    def finish(self) -> list[Episode]:
        """Close the open episodes at the current state; all episodes, in closing order."""
        for i, cur in enumerate(self._open):
            if cur is not None and cur.start < self._before.state.step:
                self._close(i, cur, self._before)
            self._open[i] = None
        return self.episodes

    def _close(self, robot: int, cur: _Open, end: _Facts) -> None:
        taken = pucks_taken(cur.held, self._held(end)[robot], cur.sizes, self.min_cluster)
        self.episodes.append(Episode(robot, cur.tag[0], cur.start, end.state.step, taken))

    def _held(self, facts: _Facts) -> list[frozenset[int]]:
        if facts.held is None:
            facts.held = [frozenset(h) for h in held_pucks(facts.state, self.geometry)]
        return facts.held

    def _sizes(self, facts: _Facts) -> np.ndarray:
        if facts.sizes is None:
            st = facts.state
            facts.sizes = puck_cluster_sizes(st.puck_xy, st.puck_colour, self.sim.config)
        return facts.sizes
