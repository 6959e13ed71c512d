"""Clusters as the code's controllers see them, and how they choose among them.

The authors' ``LocalMap`` (src/localmap/LocalMap.java) turns each frame into puck positions
on the ground, joins pucks of one colour closer than ``CLUSTER_DISTANCE_THRESHOLD`` into
clusters (``extractClusters``), and filters them for targeting (``filterClusters``). We
build the same from the percept's blobs alone (camera-only, no simulator knowledge):

- each blob's ground point (camera frame: x ahead of the camera, y left) comes from its
  bearing and range; its puck count is its ground area over a lone puck's at that range
  (``SensorFacts.puck_area_by_range``, measured by ``camera.puck_area`` and handed over by
  the simulation, unless the config sets ``controller.clusters.area_by_range`` or
  ``area_of_one``: touching plain discs merge into one blob, where the code's DotPucks stay
  apart);
- a blob of k pucks is taken as a disc of k pucks' area: it reaches ``link + (R - r)``
  from its centre, R its equivalent radius, r a puck's (for one puck: the code's rule);
- blobs of one colour whose reaches overlap form a cluster (size: their pucks; centroid:
  their size-weighted mean), as the code's connected components;
- a laden robot's held puck is not a blob (vision crops a laden frame above the gripper), so
  it joins as a blob of one at the pocket, as the code's hole blob does.

Only pucks inside the code's sensed area count (the local map's, ``controller.vfh.
map_forward`` x ``map_side``): its simulated camera senses only its grid calibration.
Filtering for targets follows ``filterClusters``, except that "near another robot" is
vision's per-blob ``near_robot`` (a ROBOT pixel within ``colour_seek.robot_filter_px``)
rather than the code's 10 cm on the ground. The selection rules are ``ExtremaSelector``
and ``ClusterTargetSelector``
(src/controllers/cluster/), with Deneubourg et al.'s probabilities (``Deneubourg.java``).
How close the camera-only sizes come to the code's view (true clusters of the pucks in the
sensed area, same link rule), ``python studies/cluster_sizes.py --steps 1000`` (cachecons,
3 robots, seed 0, every 10th step): of 1,049 true clusters in view 91.8 % are found, 84.0 %
sized exactly and 90.0 % within one puck; the largest cluster of a colour in view (the cache
rule's candidate) has the true largest size in 84.9 % of 584 frames. Close enough to be the
default: the code's own view is no oracle either (its dots are hidden behind robots too).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from patchsort.config import Config
from patchsort.percept import NO_FACTS, Blob, Percept, SensorFacts

#: range (cm from the camera) of the first entry of a lone-puck area table
#: (``controller.clusters.area_by_range``, ``SensorFacts.puck_area_by_range``)
FIRST_RANGE = 8.0


def pickup_prob(size: float, k1: float) -> float:
    """Deneubourg et al.'s pick-up probability (k1 / (k1 + size))^2 (``Deneubourg``)."""
    p = k1 / (k1 + size)
    return p * p


def deposit_prob(size: float, k2: float) -> float:
    """Deneubourg et al.'s deposit probability (size / (k2 + size))^2 (``Deneubourg``)."""
    p = size / (k2 + size)
    return p * p


@dataclass(frozen=True)
class Spot:
    """One blob as a ground patch: camera-frame point, colour, estimated pucks, reach."""

    x: float
    y: float
    colour: int
    size: int
    reach: float
    near_robot: bool = False
    held: bool = False

    def distance(self, x: float, y: float) -> float:
        return math.hypot(self.x - x, self.y - y)


@dataclass(frozen=True)
class Cluster:
    """Pucks of one colour joined by the link rule (the code's ``Cluster``).

    Attributes:
        colour: colour code (the code's ``puckType``).
        size: number of pucks (estimated from blob areas).
        x, y: centroid on the ground, camera frame, cm.
        spots: its blobs.
    """

    colour: int
    size: int
    x: float
    y: float
    spots: tuple[Spot, ...] = field(default_factory=tuple)

    @property
    def bearing(self) -> float:
        """atan2 of the centroid seen from the camera (the code steers by this)."""
        return math.atan2(self.y, self.x)

    def contains(self, x: float, y: float) -> bool:
        """Whether one of its pucks lies within the link distance of (x, y) (the code's
        ``cachePointInCluster`` and ``getContainingCluster`` test)."""
        return any(s.distance(x, y) < s.reach for s in self.spots)

    def neighbours(self, other: Cluster, link: float, radius: float) -> bool:
        """Whether any of its pucks lies within the link distance of one of ``other``'s
        (``Cluster.isNeighbourTo``)."""
        return any(_linked(a, b, link, radius) for a in self.spots for b in other.spots)

    @property
    def held(self) -> bool:
        """Whether the robot's own held puck is part of it (the code's carried cluster)."""
        return any(s.held for s in self.spots)


def _linked(a: Spot, b: Spot, link: float, radius: float) -> bool:
    return a.distance(b.x, b.y) < a.reach + b.reach - link


class ClusterView:
    """Turns one percept into the code's raw and filtered clusters.

    Built per robot as ``ClusterView(config, facts)``; ``see(percept)`` returns a ``Seen``.
    """

    def __init__(self, config: Config, facts: SensorFacts = NO_FACTS) -> None:
        p = config.controller.clusters
        from patchsort.world.bodies import RobotGeometry

        geom = RobotGeometry.from_config(config)
        self.params = p
        self.view_ahead = config.controller.vfh.map_forward
        self.view_side = config.controller.vfh.map_side
        self.radius = config.pucks.radius
        self.link = p.link_diameters * config.pucks.diameter
        self.camera_x = geom.camera_x
        self.held_x = geom.gripper_centre - geom.camera_x
        self._area = _area_rule(config, facts)

    def spot(self, blob: Blob) -> Spot | None:
        """The blob as a ground patch, or None when it lies outside the sensed area."""
        x, y = self.ground_point(blob)
        if not (0.0 < x <= self.view_ahead and abs(y) <= self.view_side):
            return None
        size = max(1, round(blob.area / self._area(blob.distance)))
        return Spot(x, y, blob.colour, size, self._reach(size), blob.near_robot)

    def ground_point(self, blob: Blob) -> tuple[float, float]:
        """Camera-frame ground point of a blob, from its bearing (seen from the robot's
        centre) and its distance (from the camera)."""
        if not (math.isfinite(blob.bearing) and math.isfinite(blob.distance)):
            return (math.inf, math.inf)
        c, s = math.cos(blob.bearing), math.sin(blob.bearing)
        cx = self.camera_x
        rho = cx * c + math.sqrt(max(0.0, blob.distance ** 2 - (cx * s) ** 2))
        return (rho * c - cx, rho * s)

    def _reach(self, size: int) -> float:
        return self.link + self.radius * (math.sqrt(size) - 1.0)

    def see(self, percept: Percept) -> Seen:
        """The raw and the filtered clusters of a frame."""
        spots = [s for s in map(self.spot, percept.blobs) if s is not None]
        carrying = percept.carrying
        if carrying is not None:
            spots.append(Spot(self.held_x, 0.0, carrying, 1, self._reach(1), held=True))
        raw = self._clusters(spots)
        return Seen(raw, self._filter(raw, carrying), carrying)

    def _clusters(self, spots: list[Spot]) -> list[Cluster]:
        out = []
        for colour in sorted({s.colour for s in spots}):
            group = [s for s in spots if s.colour == colour]
            for part in _components(group, self.link, self.radius):
                n = sum(s.size for s in part)
                x = sum(s.x * s.size for s in part) / n
                y = sum(s.y * s.size for s in part) / n
                out.append(Cluster(colour, n, x, y, tuple(part)))
        return out

    def _filter(self, raw: list[Cluster], carrying: int | None) -> list[Cluster]:
        """``LocalMap.filterClusters``: not near a robot, not the held puck's, reachable,
        and when laden of the carried colour and not beside another colour's cluster."""
        kept = []
        for c in raw:
            if any(s.near_robot for s in c.spots) or c.held:
                continue
            if not self.reachable(c.x, c.y):
                continue
            if carrying is not None:
                if c.colour != carrying:
                    continue
                if any(o.colour != c.colour and c.neighbours(o, self.link, self.radius)
                       for o in raw):
                    continue
            kept.append(c)
        return kept

    def reachable(self, x: float, y: float) -> bool:
        """Outside both turning circles beside the camera (``LocalMap.isReachable``)."""
        r = self.params.turning_radius
        return math.hypot(x, min(abs(r - y), abs(r + y))) > r


def _components(spots: list[Spot], link: float, radius: float) -> list[list[Spot]]:
    """Connected components of the link graph, in the order of their first spot."""
    n = len(spots)
    label = list(range(n))

    def root(i: int) -> int:
        while label[i] != i:
            label[i] = label[label[i]]
            i = label[i]
        return i

    for i in range(n):
        for j in range(i + 1, n):
            if _linked(spots[i], spots[j], link, radius):
                label[root(i)] = root(j)
    groups: dict[int, list[Spot]] = {}
    for i in range(n):
        groups.setdefault(root(i), []).append(spots[i])
    return list(groups.values())


@dataclass(frozen=True)
class Seen:
    """One frame's clusters: ``raw`` (all in view, the held puck's included) and ``kept``
    (the filtered ones targets are chosen from), and the carried colour."""

    raw: list[Cluster]
    kept: list[Cluster]
    carrying: int | None

    @property
    def carried(self) -> Cluster | None:
        """The cluster the held puck belongs to (``getCarriedCluster``)."""
        return next((c for c in self.raw if c.held), None)

    def raw_of(self, colour: int) -> list[Cluster]:
        """``getUnfilteredClustersOfType``."""
        return [c for c in self.raw if c.colour == colour]

    def without(self, colours: set[int]) -> Seen:
        """The same frame with the kept clusters of ``colours`` removed
        (``postFilterClusters``)."""
        return Seen(self.raw, [c for c in self.kept if c.colour not in colours], self.carrying)


class ExtremaSelector:
    """Of the kept clusters, the largest (laden) or smallest (unladen) is chosen with
    Deneubourg et al.'s probability (src/controllers/cluster/ExtremaSelector.java).

    Ties go to the cluster nearer the mid-line. One draw from ``rng`` per call with a
    cluster in view (none when ``always_isolated`` picks a lone smallest puck).
    """

    def __init__(self, k1: float, k2: float, rng: np.random.Generator,
                 always_isolated: bool = False) -> None:
        self.k1 = k1
        self.k2 = k2
        self.rng = rng
        self.always_isolated = always_isolated

    def extreme(self, clusters: list[Cluster], largest: bool) -> Cluster | None:
        """The code's scan for the extreme cluster (first wins, ties to the mid-line)."""
        if not clusters:
            return None
        best = clusters[0]
        for c in clusters:
            if largest and c.size > best.size or not largest and c.size < best.size:
                best = c
            elif c.size == best.size and abs(c.y) < abs(best.y):
                best = c
        return best

    def probability(self, cluster: Cluster, largest: bool) -> float:
        """``ClusterTargetSelector.getProb``: a negative constant means always."""
        if largest:
            return 1.0 if self.k2 < 0 else deposit_prob(cluster.size, self.k2)
        return 1.0 if self.k1 < 0 else pickup_prob(cluster.size, self.k1)

    def select(self, clusters: list[Cluster], largest: bool) -> Cluster | None:
        """``selectCluster``: the extreme cluster if the draw accepts it, else None."""
        best = self.extreme(clusters, largest)
        if best is None:
            return None
        if not largest and self.always_isolated and best.size == 1:
            return best
        return best if self.rng.random() < self.probability(best, largest) else None


def pickup_puck(cluster: Cluster, link: float) -> Cluster:
    """One puck of a cluster to pick up (``selectPickupPuckCluster``): of its leftmost and
    rightmost blobs the one of fewer pucks (the code: of fewer neighbours; ties to the
    left), as a cluster of one at that blob's point."""
    left = max(cluster.spots, key=lambda s: s.y)
    right = min(cluster.spots, key=lambda s: s.y)
    s = left if left.size <= right.size else right
    return Cluster(s.colour, 1, s.x, s.y, (Spot(s.x, s.y, s.colour, 1, link, s.near_robot),))


def select_target(selector: ExtremaSelector, view: ClusterView, seen: Seen,
                  largest: bool, isolate: bool) -> Cluster | None:
    """``ClusterTargetSelector.selectTarget``: the chosen cluster, or when ``isolate`` one
    puck of it if reachable."""
    chosen = selector.select(seen.kept, largest)
    if chosen is None or not isolate:
        return chosen
    one = pickup_puck(chosen, view.link)
    return one if view.reachable(one.x, one.y) else None


def match_target(view: ClusterView, seen: Seen, last: Cluster, distance: float
                 ) -> Cluster | None:
    """``ProbSeekController.matchTarget``: the puck (unladen) or cluster centroid (laden)
    nearest the last target's place within ``distance``, if reachable; else None. The last
    place is not moved by the robot's motion since (nor is it in the code)."""
    found: Cluster | None = None
    best = distance
    if seen.carrying is None:
        for c in seen.kept:
            for s in c.spots:
                d = s.distance(last.x, last.y)
                if d < best:
                    best, found = d, Cluster(c.colour, 1, s.x, s.y, (s,))
    else:
        for c in seen.kept:
            d = math.hypot(c.x - last.x, c.y - last.y)
            if d < best:
                best, found = d, c
    if found is None or not view.reachable(found.x, found.y):
        return None
    return found


def _area_rule(config: Config, facts: SensorFacts) -> Callable[[float], float]:
    """The lone-puck area at a range: the config's constant (``area_of_one``), else its table
    by range (``area_by_range``), else the camera's (``facts.puck_area_by_range``, measured
    by the simulation; control/ never imports the camera)."""
    p = config.controller.clusters
    fixed = p.area_of_one
    if fixed is not None:
        return lambda d: fixed
    table = p.area_by_range if p.area_by_range is not None else facts.puck_area_by_range
    if table is None:
        raise ValueError("controller.clusters.area_by_range: not set and not measured; "
                         "build the controllers with patchsort.simulation.controller_facts"
                         "(config), which measures it from the camera")
    areas = np.asarray(table, dtype=float)
    ranges = FIRST_RANGE + np.arange(len(areas))

    def area(d: float) -> float:
        return float(np.interp(d if math.isfinite(d) else ranges[-1], ranges, areas))

    return area
