"""Compiled gather of body poses from a ``pymunk.batch`` table into snapshot arrays.

Chipmunk lists bodies in its own order, which changes as bodies fall asleep and wake up, so
each of our bodies is found by its id. One compiled call replaces a dozen small numpy calls,
each of which costs microseconds when the caches are cold after a physics step.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np


@nb.njit(cache=True, nogil=True)
def gather_poses(ids: np.ndarray, table: np.ndarray, pos_col: int, angle_col: int,
                 our_ids: np.ndarray, n_pucks: int
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """Puck centres (P, 2), robot centres (N, 2) and headings (N,) wrapped into [-pi, pi] as
    ``numpy.mod(a + pi, 2 pi) - pi`` wraps them (rounding can give +pi) of the
    bodies ``our_ids`` (pucks first), from batch rows ``ids`` / ``table``; the flag is
    False if some body is missing from the table."""
    order = np.argsort(ids)
    sorted_ids = ids[order]
    n = our_ids.shape[0]
    puck_xy = np.empty((n_pucks, 2))
    robot_xy = np.empty((n - n_pucks, 2))
    heading = np.empty(n - n_pucks)
    for k in range(n):
        at = np.searchsorted(sorted_ids, our_ids[k])
        if at >= sorted_ids.shape[0] or sorted_ids[at] != our_ids[k]:
            return puck_xy, robot_xy, heading, False
        row = table[order[at]]
        if k < n_pucks:
            puck_xy[k, 0], puck_xy[k, 1] = row[pos_col], row[pos_col + 1]
        else:
            r = k - n_pucks
            robot_xy[r, 0], robot_xy[r, 1] = row[pos_col], row[pos_col + 1]
            heading[r] = np.mod(row[angle_col] + math.pi, 2.0 * math.pi) - math.pi
    return puck_xy, robot_xy, heading, True
