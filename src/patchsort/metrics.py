"""Sorting metrics: pure functions of puck positions and colours (SPEC 4, paper III-B).

The paper writes puck positions into a coarse grid (cell = one puck diameter) and labels
8-connected components per colour; ``rule="distance"`` links pucks whose centres are closer
than ``link_distance`` diameters instead. Completion is the sum over colours of that colour's
largest cluster, over the number of pucks, in percent. Over a logged series, ``time_to``
gives the first step at a level (the paper's time to 40 %, the authors' code's steps to
50 %) and ``time_weighted_completion`` the authors' code's one-number summary of a trial.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from patchsort.config import Config

EIGHT = np.ones((3, 3), dtype=int)


def grid_clusters(xy: np.ndarray, cell: float, origin: tuple[float, float] = (0.0, 0.0)
                  ) -> np.ndarray:
    """Cluster label (0..K-1) per puck: 8-connected occupied cells of a grid of size ``cell``
    whose corner is ``origin`` (the table's corner, so the grid is fixed to the table)."""
    if len(xy) == 0:
        return np.zeros(0, dtype=np.int64)
    ij = np.maximum(np.floor((xy - np.asarray(origin)) / cell), 0).astype(np.int64)
    grid = np.zeros(ij.max(axis=0) + 1, dtype=bool)
    grid[ij[:, 0], ij[:, 1]] = True
    labels, _ = ndimage.label(grid, structure=EIGHT)
    return labels[ij[:, 0], ij[:, 1]].astype(np.int64) - 1


def link_length(config: Config) -> float:
    """The distance rule's link in cm: ``metrics.link_distance`` in ``metrics.link_units``.

    The distance rule is the completion of the authors' later code
    (src/analysis/Analyze.java: per colour file of puck centres,
    ``PositionList.getClusterStats`` -> ``LocalMap.extractClusters``: connected components
    of "distance < threshold", the largest per colour summed, over ``Arena.nPucks``, times
    100). The code's active threshold, ``LocalMap.CLUSTER_DISTANCE_THRESHOLD = 1.5f``, is in
    its world units, cm, tuned for the local map's blob centres; on puck centres (6.3 cm
    apart when touching) it links nothing. Its commented-out value, ``1.5f * Puck.WIDTH``
    (9.45 cm), is our default link; ``link_units = "cm"`` gives the active one. The code
    compares in float32 after a round trip of the positions through text; we compare
    squared distances in float64, which differs only for pairs within rounding of the
    threshold.
    """
    m = config.metrics
    return m.link_distance * (config.pucks.diameter if m.link_units == "diameters" else 1.0)


def distance_clusters(xy: np.ndarray, link: float) -> np.ndarray:
    """Cluster label per puck: connected components of 'centres closer than ``link``'."""
    n = len(xy)
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    d2 = ((xy[:, None, :] - xy[None, :, :]) ** 2).sum(axis=-1)
    i, j = np.nonzero(np.triu(d2 < link * link, k=1))
    graph = coo_matrix((np.ones(len(i)), (i, j)), shape=(n, n))
    _, labels = connected_components(graph, directed=False)
    return labels.astype(np.int64)


@dataclass(frozen=True)
class SortingMetrics:
    """Cluster statistics of one layout.

    Attributes:
        completion: percent of pucks in the largest cluster of their colour.
        n_clusters: clusters over all colours.
        clusters: per colour, number of clusters.
        largest: per colour, size of the largest cluster.
        mean: per colour, mean cluster size.
        entropy: spatial entropy of the layout (see ``spatial_entropy``).
    """

    completion: float
    n_clusters: int
    clusters: tuple[int, ...]
    largest: tuple[int, ...]
    mean: tuple[float, ...]
    entropy: float


def cluster_sizes(xy: np.ndarray, colour: np.ndarray, n_colours: int, config: Config
                  ) -> list[np.ndarray]:
    """Per colour, the sizes of its clusters (in pucks), largest first.

    The grid rule is counted by a compiled union-find over the pucks (``grid_cluster_sizes``:
    the sizes ``grid_clusters`` gives, which ``scipy.ndimage.label`` computes and the tests
    compare against), since the environment's rewards ask for them whenever a puck changes
    cell, and scipy's call costs more than the few pucks' arithmetic.
    """
    d = config.pucks.diameter
    if config.metrics.rule == "grid":
        sizes, per_colour = grid_cluster_sizes(
            np.ascontiguousarray(xy, dtype=np.float64).reshape(-1, 2),
            np.ascontiguousarray(colour, dtype=np.int64), n_colours, d,
            -config.table.size_x / 2, -config.table.size_y / 2)
        ends = np.cumsum(per_colour).tolist()
        return [sizes[e - c:e] for e, c in zip(ends, per_colour.tolist(), strict=True)]
    out = []
    for k in range(n_colours):
        labels = distance_clusters(xy[colour == k], link_length(config))
        counts = np.bincount(labels) if len(labels) else np.zeros(0, dtype=np.int64)
        out.append(np.sort(counts[counts > 0])[::-1])
    return out


@nb.njit(cache=True, nogil=True)
def _root(parent: np.ndarray, a: int) -> int:
    while parent[a] != a:
        parent[a] = parent[parent[a]]
        a = parent[a]
    return a


@nb.njit(cache=True, nogil=True)
def grid_cluster_sizes(xy: np.ndarray, colour: np.ndarray, n_colours: int, cell: float,
                       ox: float, oy: float) -> tuple[np.ndarray, np.ndarray]:
    """The grid rule's cluster sizes of every colour: (sizes, per_colour), the sizes of
    colour 0's clusters largest first, then colour 1's, ..., and how many each colour has.

    A puck's cell is ``grid_clusters``' (floor of (position - corner) / cell, clamped at 0,
    the same operations in the same order); two pucks of one colour are in one cluster when
    a chain of their cells, each equal or 8-adjacent to the next, joins them, which is
    8-connectivity of the occupied cells.
    """
    n = xy.shape[0]
    ci = np.empty(n, dtype=np.int64)
    cj = np.empty(n, dtype=np.int64)
    for a in range(n):
        ci[a] = max(math.floor((xy[a, 0] - ox) / cell), 0.0)
        cj[a] = max(math.floor((xy[a, 1] - oy) / cell), 0.0)
    parent = np.arange(n)
    for a in range(n):
        for b in range(a + 1, n):
            if (colour[a] == colour[b] and abs(ci[a] - ci[b]) <= 1
                    and abs(cj[a] - cj[b]) <= 1):
                ra, rb = _root(parent, a), _root(parent, b)
                if ra != rb:
                    parent[max(ra, rb)] = min(ra, rb)
    count = np.zeros(n, dtype=np.int64)
    for a in range(n):
        count[_root(parent, a)] += 1
    per_colour = np.zeros(n_colours, dtype=np.int64)
    for a in range(n):
        if count[a] > 0 and 0 <= colour[a] < n_colours:  # other codes are no colour's
            per_colour[colour[a]] += 1
    sizes = np.empty(per_colour.sum(), dtype=np.int64)
    start = np.zeros(n_colours + 1, dtype=np.int64)
    for k in range(n_colours):
        start[k + 1] = start[k] + per_colour[k]
    fill = start[:n_colours].copy()
    for a in range(n):
        if count[a] > 0 and 0 <= colour[a] < n_colours:
            sizes[fill[colour[a]]] = count[a]
            fill[colour[a]] += 1
    for k in range(n_colours):
        sizes[start[k]:start[k + 1]] = np.sort(sizes[start[k]:start[k + 1]])[::-1]
    return sizes, per_colour


def spatial_entropy(xy: np.ndarray, colour: np.ndarray, n_colours: int, cell: float) -> float:
    """Mean over colours of the Shannon entropy (bits) of that colour's pucks over grid cells
    of size ``cell`` (Gutowitz's spatial entropy at one scale): 0 when each colour's pucks
    share one cell, log2(n) when they are spread one per cell. Lower is more sorted."""
    total = 0.0
    for k in range(n_colours):
        pts = xy[colour == k]
        if len(pts) == 0:
            continue
        ij = np.floor(pts / cell).astype(np.int64)
        _, counts = np.unique(ij, axis=0, return_counts=True)
        p = counts / counts.sum()
        total += float(-(p * np.log2(p)).sum())
    return total / max(n_colours, 1)


def sorting_metrics(xy: np.ndarray, colour: np.ndarray, config: Config) -> SortingMetrics:
    """All metrics of one layout under the config's cluster rule."""
    n_col = len(config.pucks.colours)
    sizes = cluster_sizes(xy, colour, n_col, config)
    largest = tuple(int(s[0]) if len(s) else 0 for s in sizes)
    n = len(xy)
    completion = 100.0 * sum(largest) / n if n else 100.0
    return SortingMetrics(
        completion=completion,
        n_clusters=int(sum(len(s) for s in sizes)),
        clusters=tuple(len(s) for s in sizes),
        largest=largest,
        mean=tuple(float(s.mean()) if len(s) else 0.0 for s in sizes),
        entropy=spatial_entropy(xy, colour, n_col, 2.0 * config.pucks.diameter),
    )


def metric_columns(colours: list[str] | tuple[str, ...]) -> list[str]:
    """Column names of a metrics row after ``step``: the issue's fixed prefix, then extras."""
    return (["completion", "n_clusters"] + [f"largest_{c}" for c in colours]
            + [f"clusters_{c}" for c in colours] + [f"mean_{c}" for c in colours] + ["entropy"])


def metric_row(m: SortingMetrics) -> list[float]:
    """Values in the order of ``metric_columns``."""
    return [m.completion, m.n_clusters, *m.largest, *m.clusters, *m.mean, m.entropy]


def time_to(steps: np.ndarray, completion: np.ndarray, level: float) -> int | None:
    """First logged step at which completion >= ``level`` percent, or None if never."""
    hit = np.flatnonzero(np.asarray(completion) >= level)
    return int(np.asarray(steps)[hit[0]]) if len(hit) else None


def time_weighted_completion(steps: np.ndarray, completion: np.ndarray) -> float:
    """The authors' time-weighted completion of one trial, a fraction in [0, 1].

    As ``timeWeightedCompletion`` in ``computeEnsembleData`` of the authors' code
    (BOTSlab/PuckSwarm, src/analysis/Analyze.java): the sum over the logged rows of
    ``step * completion / 100``, divided by the sum of the logged steps. Late rows weigh
    more, so a trial scores high by being sorted at the end and by having got there early;
    it is 1 only if completion is 100 % at every logged step after step 0. (The code's
    fork for robot aggregation, AnalyzeAggregate.java, uses an unweighted time average
    instead; Analyze.java is the one for pucks.)

    Args:
        steps: the logged steps (step 0 weighs nothing).
        completion: completion in percent at those steps.

    Returns:
        The weighted mean completion as a fraction; nan when the steps sum to 0 (a series
        of step 0 alone, where the code would divide by zero).
    """
    s = np.asarray(steps, dtype=float)
    total = float(s.sum())
    if total == 0.0:
        return float("nan")
    return float((s * np.asarray(completion, dtype=float) / 100.0).sum() / total)
