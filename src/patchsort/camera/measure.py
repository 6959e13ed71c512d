"""Compiled per-frame measurements: label images -> the numbers a percept is made of.

One pass over each frame counts ROBOT and active pixels, records the runs of ROBOT pixels
per row and labels the puck pixels' 8-connected components per colour (union-find over
the four already-visited neighbours). A second pass over the puck pixels only sums each
blob's pixels, ground area and centre, marks whether it reaches the gripper rows, and
whether it lies within ``robot_filter_px`` of a ROBOT pixel. The nearest blob pixel to any
outside pixel is always one with an outside 8-neighbour, so only those are measured
against the ROBOT runs of the rows within reach. Zone and BZ counts read the calibration's
pixel lists. ``scipy.ndimage.label`` is the oracle of the labelling in the tests.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from patchsort.camera.labels import MASKED, PUCK0, ROBOT, WALL

# columns of the per-frame count table (then n_colours BZ counts, n_colours gripper counts)
C_WALL_L, C_WALL_R, C_ROBOT_L, C_ROBOT_R, C_ROBOT, C_ACTIVE, C_BLOBS, C_FIRST_BLOB = range(8)
N_FIXED = 8
# columns of the blob table
B_COLOUR, B_PIXELS, B_AREA, B_ROW, B_COL, B_NEAR, B_GRIP, B_BEARING, B_DIST = range(9)
B_GX, B_GY = 9, 10  # area-weighted ground point sums (the fallback centre)
B_RMIN, B_RMAX, B_CMIN, B_CMAX = 11, 12, 13, 14  # bounding box
N_BLOB = 15


@nb.njit(cache=True, nogil=True, inline="always")
def _find(parent: np.ndarray, a: int) -> int:
    root = a
    while parent[root] != root:
        root = parent[root]
    while parent[a] != root:
        nxt = parent[a]
        parent[a] = root
        a = nxt
    return root


@nb.njit(cache=True, nogil=True, inline="always")
def _union(parent: np.ndarray, cur: int, other: int) -> int:
    """Join the component ``other`` to ``cur`` (0: none yet); the smaller root wins."""
    rb = _find(parent, other)
    if cur == 0:
        return rb
    ra = _find(parent, cur)
    if ra == rb:
        return ra
    if ra < rb:
        parent[rb] = ra
        return ra
    parent[ra] = rb
    return rb


@nb.njit(cache=True, nogil=True)
def _count(lab: np.ndarray, idx: np.ndarray, value: int) -> int:
    n = 0
    for k in range(idx.shape[0]):
        if lab[idx[k]] == value:
            n += 1
    return n


@nb.njit(cache=True, nogil=True, parallel=True)
def measure_frames(labels: np.ndarray, h: int, w: int, n_col: int, bz_index: np.ndarray,
                   wall_l: np.ndarray, wall_r: np.ndarray, robot_l: np.ndarray,
                   robot_r: np.ndarray, grip_index: np.ndarray, grip_rows: np.ndarray,
                   area: np.ndarray, ground: np.ndarray, has_ground: np.ndarray,
                   cam_x: float, radius_px: float, stats: np.ndarray, spans: np.ndarray,
                   counts: np.ndarray, blobs: np.ndarray, ids_out: np.ndarray,
                   write_ids: bool) -> None:
    """Measure frames ``labels`` (M, H*W) into ``counts`` (M, 8 + 2 n_col) and ``blobs``.

    ``wall_l`` .. ``robot_r`` are the flat pixel indices of the avoidance zones. Frame m's
    blobs are rows ``counts[m, C_FIRST_BLOB]`` (= m*H*W) onwards of ``blobs`` (capacity
    M*H*W), so frames are measured in parallel threads without sharing anything.
    ``stats`` and ``spans`` are the renderer's (or ``scan_frames``'s): ROBOT and unmasked
    counts, and per row the columns holding the puck and ROBOT pixels. With ``write_ids``
    the 1-based blob number of every puck pixel goes to ``ids_out`` (M, H*W), which must be
    zero-filled.
    """
    npx = h * w
    for m in nb.prange(labels.shape[0]):  # frames are independent: one thread each
        ids = np.empty(npx, dtype=np.int32)
        parent = np.empty(npx + 1, dtype=np.int32)
        final = np.empty(npx + 1, dtype=np.int32)
        pix = np.empty(npx, dtype=np.int32)
        runs_a = np.empty((h, w // 2 + 1), dtype=np.int32)
        runs_b = np.empty((h, w // 2 + 1), dtype=np.int32)
        runs_n = np.zeros(h, dtype=np.int32)
        lab = labels[m]
        row = counts[m]
        row[C_WALL_L] = _count(lab, wall_l, WALL)
        row[C_WALL_R] = _count(lab, wall_r, WALL)
        row[C_ROBOT_L] = _count(lab, robot_l, ROBOT)
        row[C_ROBOT_R] = _count(lab, robot_r, ROBOT)
        for k in range(n_col):
            row[N_FIXED + k] = 0
            row[N_FIXED + n_col + k] = 0
        for k in range(bz_index.shape[0]):
            v = lab[bz_index[k]] - PUCK0
            if 0 <= v < n_col:
                row[N_FIXED + v] += 1
        for k in range(grip_index.shape[0]):
            v = lab[grip_index[k]] - PUCK0
            if 0 <= v < n_col:
                row[N_FIXED + n_col + v] += 1
        # pass 1: ROBOT runs and provisional components, inside the rows' spans only
        sp = spans[m]
        n_robot = stats[m, 0]
        n_pix = 0
        n_prov = 0
        for i in range(h):
            runs_n[i] = 0
            in_run = False
            base = i * w
            for j in range(sp[i, 2], sp[i, 3]):
                if lab[base + j] == ROBOT:
                    if not in_run:
                        runs_a[i, runs_n[i]] = j
                        in_run = True
                    runs_b[i, runs_n[i]] = j
                elif in_run:
                    runs_n[i] += 1
                    in_run = False
            if in_run:
                runs_n[i] += 1
            for j in range(sp[i, 0], sp[i, 1]):
                p = base + j
                v = lab[p]
                if v < PUCK0:
                    continue
                cur = 0
                if j > 0 and lab[p - 1] == v:
                    cur = _union(parent, cur, ids[p - 1])
                if i > 0:
                    if j > 0 and lab[p - w - 1] == v:
                        cur = _union(parent, cur, ids[p - w - 1])
                    if lab[p - w] == v:
                        cur = _union(parent, cur, ids[p - w])
                    if j < w - 1 and lab[p - w + 1] == v:
                        cur = _union(parent, cur, ids[p - w + 1])
                if cur == 0:
                    n_prov += 1
                    parent[n_prov] = n_prov
                    cur = n_prov
                ids[p] = cur
                pix[n_pix] = p
                n_pix += 1
        row[C_ROBOT] = n_robot
        row[C_ACTIVE] = stats[m, 1]
        # pass 2: final blob numbers in scan order, then sums
        for k in range(1, n_prov + 1):
            final[k] = -1
        first = m * npx  # frame m's own rows of the blob table (a frame has < npx blobs)
        n_blob = 0
        for k in range(n_pix):
            p = pix[k]
            root = _find(parent, ids[p])
            b = final[root]
            if b < 0:
                b = n_blob
                final[root] = b
                n_blob += 1
                for f in range(N_BLOB):
                    blobs[first + b, f] = 0.0
                blobs[first + b, B_COLOUR] = lab[p] - PUCK0
                blobs[first + b, B_RMIN] = h
                blobs[first + b, B_CMIN] = w
            k_b = first + b
            i, j = p // w, p % w
            blobs[k_b, B_PIXELS] += 1.0
            a_p = area[p]
            blobs[k_b, B_AREA] += a_p
            blobs[k_b, B_GX] += a_p * ground[p, 0]
            blobs[k_b, B_GY] += a_p * ground[p, 1]
            blobs[k_b, B_ROW] += i
            blobs[k_b, B_COL] += j
            if grip_rows[i]:
                blobs[k_b, B_GRIP] = 1.0
            if write_ids:
                ids_out[m, p] = b + 1
            if i < blobs[k_b, B_RMIN]:
                blobs[k_b, B_RMIN] = i
            blobs[k_b, B_RMAX] = max(blobs[k_b, B_RMAX], i)
            blobs[k_b, B_CMIN] = min(blobs[k_b, B_CMIN], j)
            blobs[k_b, B_CMAX] = max(blobs[k_b, B_CMAX], j)
        if n_robot > 0:
            _near_robot(lab, pix, n_pix, ids, parent, final, blobs, first, n_blob, runs_a,
                        runs_b, runs_n, h, w, radius_px)
        for b in range(n_blob):
            _finish_blob(blobs[first + b], w, ground, has_ground, cam_x)
        row[C_BLOBS] = n_blob
        row[C_FIRST_BLOB] = first


@nb.njit(cache=True, nogil=True)
def _near_robot(lab: np.ndarray, pix: np.ndarray, n_pix: int, ids: np.ndarray,
                parent: np.ndarray, final: np.ndarray, blobs: np.ndarray, first: int,
                n_blob: int, runs_a: np.ndarray, runs_b: np.ndarray, runs_n: np.ndarray,
                h: int, w: int, radius: float) -> None:
    """Mark blobs with a pixel within ``radius`` of a ROBOT pixel. Only blobs whose box,
    grown by the radius, meets a ROBOT run are examined, and of those only edge pixels."""
    ri = int(math.floor(radius))
    r2 = radius * radius
    cand = np.zeros(n_blob, dtype=np.bool_)
    any_cand = False
    for b in range(n_blob):
        rec = blobs[first + b]
        c0, c1 = rec[B_CMIN] - ri, rec[B_CMAX] + ri
        for ii in range(max(0, int(rec[B_RMIN]) - ri), min(h, int(rec[B_RMAX]) + ri + 1)):
            for r in range(runs_n[ii]):
                if runs_a[ii, r] <= c1 and runs_b[ii, r] >= c0:
                    cand[b] = True
            if cand[b]:
                any_cand = True
                break
    if not any_cand:
        return
    for k in range(n_pix):
        p = pix[k]
        b = final[_find(parent, ids[p])]
        if not cand[b] or blobs[first + b, B_NEAR] != 0.0:
            continue
        i, j = p // w, p % w
        if not _on_edge(lab, p, i, j, h, w):
            continue
        for di in range(-ri, ri + 1):
            ii = i + di
            if ii < 0 or ii >= h:
                continue
            for r in range(runs_n[ii]):
                dc = max(0, runs_a[ii, r] - j, j - runs_b[ii, r])
                if dc * dc + di * di <= r2:
                    blobs[first + b, B_NEAR] = 1.0
                    break
            if blobs[first + b, B_NEAR] != 0.0:
                break


@nb.njit(cache=True, nogil=True, inline="always")
def _on_edge(lab: np.ndarray, p: int, i: int, j: int, h: int, w: int) -> bool:
    """Whether pixel p has an in-image 8-neighbour of another label."""
    v = lab[p]
    for di in (-1, 0, 1):
        ii = i + di
        if ii < 0 or ii >= h:
            continue
        for dj in (-1, 0, 1):
            jj = j + dj
            if 0 <= jj < w and lab[ii * w + jj] != v:
                return True
    return False


@nb.njit(cache=True, nogil=True)
def _finish_blob(rec: np.ndarray, w: int, ground: np.ndarray, has_ground: np.ndarray,
                 cam_x: float) -> None:
    """Mean row/col, and the bearing and distance of the centre pixel's ground point (if
    the centre pixel images no floor: of the blob's area-weighted mean ground point)."""
    n = rec[B_PIXELS]
    rec[B_ROW] /= n
    rec[B_COL] /= n
    p = int(math.floor(rec[B_ROW] + 0.5)) * w + int(math.floor(rec[B_COL] + 0.5))
    if has_ground[p]:
        gx, gy = ground[p, 0], ground[p, 1]
    elif rec[B_AREA] > 0.0:
        gx, gy = rec[B_GX] / rec[B_AREA], rec[B_GY] / rec[B_AREA]
    else:
        rec[B_BEARING] = np.nan
        rec[B_DIST] = np.nan
        return
    rec[B_BEARING] = math.atan2(gy, gx)
    rec[B_DIST] = math.sqrt((gx - cam_x) ** 2 + gy * gy)


@nb.njit(cache=True, nogil=True)
def scan_frames(labels: np.ndarray, h: int, w: int, stats: np.ndarray,
                spans: np.ndarray) -> None:
    """``stats`` and ``spans`` of arbitrary label images (M, H*W) by a full scan: what the
    renderer hands over for free, for label images that did not come from it."""
    for m in range(labels.shape[0]):
        lab = labels[m]
        n_robot = 0
        n_active = 0
        for i in range(h):
            lo_p, hi_p, lo_r, hi_r = w, 0, w, 0
            for j in range(w):
                v = lab[i * w + j]
                if v != MASKED:
                    n_active += 1
                if v == ROBOT:
                    n_robot += 1
                    lo_r = min(lo_r, j)
                    hi_r = j + 1
                elif v >= PUCK0:
                    lo_p = min(lo_p, j)
                    hi_p = j + 1
            spans[m, i, 0], spans[m, i, 1] = lo_p, hi_p
            spans[m, i, 2], spans[m, i, 3] = lo_r, hi_r
        stats[m, 0] = n_robot
        stats[m, 1] = n_active
