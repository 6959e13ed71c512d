"""Compiled per-frame measurements: label images -> the numbers a percept is made of.

The counts (zone, BZ, gripper, ROBOT and active pixels) come with the frame: the renderer
keeps them as it draws, from the calibration's per-pixel zone bits, and ``scan_frames``
finds the same for any label image. One pass over each row's puck and ROBOT column spans
then cuts the row into runs of equal labels: ROBOT runs are kept, puck runs are joined
into 8-connected components per colour (union-find over runs: a run meets the runs of the
row above that overlap it grown by one column). A second pass over the runs, in raster
order, numbers the blobs by their first pixel and sums each blob's pixels, ground area and
centre (adding the pixels' areas in raster order, as a pixel scan would), marks whether it
reaches the gripper rows, and whether it lies within ``robot_filter_px`` of a ROBOT pixel.
The nearest blob pixel to any outside pixel is always one with an outside 8-neighbour, so
only those are measured against the ROBOT runs of the rows within reach.
``scipy.ndimage.label`` is the oracle of the labelling in the tests.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from patchsort.camera.calibration import (
    Z_BZ,
    Z_GRIP,
    Z_ROBOT_L,
    Z_ROBOT_R,
    Z_WALL_L,
    Z_WALL_R,
    Calibration,
)
from patchsort.labels import MASKED, PUCK0, ROBOT, WALL

# columns of the per-frame count table (then n_colours BZ counts, n_colours gripper counts)
C_WALL_L, C_WALL_R, C_ROBOT_L, C_ROBOT_R, C_ROBOT, C_ACTIVE, C_BLOBS, C_FIRST_BLOB = range(8)
N_FIXED = 8
# columns of the blob table
B_COLOUR, B_PIXELS, B_AREA, B_ROW, B_COL, B_NEAR, B_GRIP, B_BEARING, B_DIST = range(9)
B_GX, B_GY = 9, 10  # area-weighted ground point sums (the fallback centre)
B_RMIN, B_RMAX, B_CMIN, B_CMAX = 11, 12, 13, 14  # bounding box
N_BLOB = 15


@nb.njit(cache=True, nogil=True, inline="always")
def zone_counts(v: int, z: int, cnt: np.ndarray, step: int) -> None:
    """Add ``step`` to the counts of row ``cnt`` that label ``v`` at a pixel of zone bits
    ``z`` is counted in (WALL in the wall zones, ROBOT in the robot zones, puck colours in
    BZ and the gripper sample)."""
    if v == WALL:
        if z & Z_WALL_L:
            cnt[C_WALL_L] += step
        if z & Z_WALL_R:
            cnt[C_WALL_R] += step
    elif v == ROBOT:
        if z & Z_ROBOT_L:
            cnt[C_ROBOT_L] += step
        if z & Z_ROBOT_R:
            cnt[C_ROBOT_R] += step
    elif v >= PUCK0:
        n_col = (cnt.shape[0] - N_FIXED) // 2
        k = v - PUCK0
        if k < n_col:
            if z & Z_BZ:
                cnt[N_FIXED + k] += step
            if z & Z_GRIP:
                cnt[N_FIXED + n_col + k] += step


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
def _union(parent: np.ndarray, a: int, b: int) -> None:
    """Join the components of runs a and b; the smaller root wins."""
    ra, rb = _find(parent, a), _find(parent, b)
    if ra < rb:
        parent[rb] = ra
    elif rb < ra:
        parent[ra] = rb


@nb.njit(cache=True, nogil=True)
def _robot_runs(lab: np.ndarray, base: int, lo: int, hi: int, runs_a: np.ndarray,
                runs_b: np.ndarray) -> int:
    """ROBOT runs [a, b] (inclusive) of one row within columns [lo, hi); their number."""
    n = 0
    in_run = False
    for j in range(lo, hi):
        if lab[base + j] == ROBOT:
            if not in_run:
                runs_a[n] = j
                in_run = True
            runs_b[n] = j
        elif in_run:
            n += 1
            in_run = False
    if in_run:
        n += 1
    return n


@nb.njit(cache=True, nogil=True)
def _puck_runs(lab: np.ndarray, i: int, w: int, lo: int, hi: int, first_prev: int,
               n_run: int, run_c0: np.ndarray, run_c1: np.ndarray, run_lab: np.ndarray,
               parent: np.ndarray) -> int:
    """Append the puck runs [c0, c1) of row i within columns [lo, hi) and join each to
    the equal-labelled runs of the row above (``first_prev`` .. the row's first run) that
    touch it diagonally or straight; returns the new number of runs."""
    base = i * w
    prev = first_prev
    end_prev = n_run
    j = lo
    while j < hi:
        v = lab[base + j]
        if v < PUCK0:
            j += 1
            continue
        k = j + 1
        while k < hi and lab[base + k] == v:
            k += 1
        r = n_run
        run_c0[r], run_c1[r], run_lab[r] = j, k, v
        parent[r] = r
        n_run += 1
        while prev < end_prev and run_c1[prev] < j:  # ends left of column j - 1
            prev += 1
        q = prev
        while q < end_prev and run_c0[q] <= k:  # starts at or left of column k
            if run_lab[q] == v:
                _union(parent, r, q)
            q += 1
        j = k
    return n_run


@nb.njit(cache=True, nogil=True, parallel=True)
def measure_frames(labels: np.ndarray, h: int, w: int, grip_rows: np.ndarray, n_grip: int,
                   area: np.ndarray, ground: np.ndarray, has_ground: np.ndarray,
                   cam_x: float, radius_px: float, spans: np.ndarray, counts: np.ndarray,
                   blobs: np.ndarray, ids_out: np.ndarray, write_ids: bool) -> None:
    """Measure frames ``labels`` (M, H*W) into ``counts`` (M, 8 + 2 n_col) and ``blobs``.

    ``counts`` comes filled but for its blob columns (the renderer's or ``scan_frames``'s),
    and so do ``spans``: per row the columns holding the puck and ROBOT pixels. Frame m's
    blobs are written from row m*H*W of ``blobs`` (capacity M*H*W), so frames are measured
    in parallel threads without sharing anything; then the frames' rows are moved
    together, frame after frame from row 0, and frame m's start at row
    ``counts[m, C_FIRST_BLOB]`` (so all blobs are one slice of the table). With
    ``write_ids`` the 1-based blob number of every puck pixel goes to ``ids_out``
    (M, H*W), which must be zero-filled.

    A laden frame (more than half of the ``n_grip`` gripper-centre pixels show one colour,
    the percept's rule) has its puck blobs labelled above the gripper rows only, as the
    code's colour-seek crops those rows before it labels: the carried puck is no blob, and
    a cluster just ahead keeps the part the gripper does not cover.
    """
    npx = h * w
    n_col = (counts.shape[1] - N_FIXED) // 2
    grip_top = h
    for i in range(h):
        if grip_rows[i]:
            grip_top = i
            break
    for m in nb.prange(labels.shape[0]):  # frames are independent: one thread each
        run_c0 = np.empty(npx, dtype=np.int32)
        run_c1 = np.empty(npx, dtype=np.int32)
        run_lab = np.empty(npx, dtype=np.uint8)
        parent = np.empty(npx, dtype=np.int32)
        run_blob = np.empty(npx, dtype=np.int32)
        row_first = np.empty(h + 1, dtype=np.int32)
        runs_a = np.empty((h, w // 2 + 1), dtype=np.int32)
        runs_b = np.empty((h, w // 2 + 1), dtype=np.int32)
        runs_n = np.empty(h, dtype=np.int32)
        lab = labels[m]
        sp = spans[m]
        top = h
        for k in range(n_col):
            if counts[m, N_FIXED + n_col + k] * 2 > n_grip:  # Percept.carrying's rule
                top = grip_top  # laden: no puck blobs in the gripper rows
        # pass 1: ROBOT runs and puck runs joined into components, in the rows' spans only
        n_run = 0
        for i in range(h):
            runs_n[i] = _robot_runs(lab, i * w, sp[i, 2], sp[i, 3], runs_a[i], runs_b[i])
            first_prev = row_first[i - 1] if i > 0 else 0
            row_first[i] = n_run
            if i < top:
                n_run = _puck_runs(lab, i, w, sp[i, 0], sp[i, 1], first_prev, n_run, run_c0,
                                   run_c1, run_lab, parent)
        row_first[h] = n_run
        first = m * npx  # frame m's own rows of the blob table (a frame has < npx blobs)
        n_blob = _sum_blobs(lab, m, h, w, row_first, run_c0, run_c1, parent, run_blob,
                            grip_rows, area, ground, blobs, first, ids_out, write_ids)
        if counts[m, C_ROBOT] > 0:
            _near_robot(lab, row_first, run_c0, run_c1, run_blob, blobs, first, n_blob,
                        runs_a, runs_b, runs_n, h, w, radius_px)
        for b in range(n_blob):
            _finish_blob(blobs[first + b], w, ground, has_ground, cam_x)
        counts[m, C_BLOBS] = n_blob
        counts[m, C_FIRST_BLOB] = first
    _pack(counts, blobs)


@nb.njit(cache=True, nogil=True)
def _pack(counts: np.ndarray, blobs: np.ndarray) -> None:
    """Move the frames' blob rows together from row 0, in frame order (rows only move
    down, so in place)."""
    top = 0
    for m in range(counts.shape[0]):
        first, n = counts[m, C_FIRST_BLOB], counts[m, C_BLOBS]
        if first != top:
            for r in range(n):
                for f in range(N_BLOB):
                    blobs[top + r, f] = blobs[first + r, f]
        counts[m, C_FIRST_BLOB] = top
        top += n


@nb.njit(cache=True, nogil=True)
def _sum_blobs(lab: np.ndarray, m: int, h: int, w: int, row_first: np.ndarray,
               run_c0: np.ndarray, run_c1: np.ndarray, parent: np.ndarray,
               run_blob: np.ndarray, grip_rows: np.ndarray, area: np.ndarray, ground: np.ndarray,
               blobs: np.ndarray, first: int, ids_out: np.ndarray, write_ids: bool) -> int:
    """Pass 2: number the blobs by their first run in raster order (each run's number to
    ``run_blob``) and sum their rows; returns the number of blobs."""
    n_run = row_first[h]
    final = np.empty(n_run, dtype=np.int32)
    for r in range(n_run):
        final[r] = -1
    n_blob = 0
    for i in range(h):
        base = i * w
        for r in range(row_first[i], row_first[i + 1]):
            root = _find(parent, r)
            b = final[root]
            rec = blobs[first + n_blob] if b < 0 else blobs[first + b]
            if b < 0:
                b = n_blob
                final[root] = b
                n_blob += 1
                for f in range(N_BLOB):
                    rec[f] = 0.0
                rec[B_COLOUR] = lab[base + run_c0[r]] - PUCK0
                rec[B_RMIN] = h
                rec[B_CMIN] = w
            j0, j1 = run_c0[r], run_c1[r]
            n = j1 - j0
            a_sum, gx, gy = rec[B_AREA], rec[B_GX], rec[B_GY]
            for p in range(base + j0, base + j1):  # pixel by pixel, as a raster scan adds
                a_p = area[p]
                a_sum += a_p
                gx += a_p * ground[p, 0]
                gy += a_p * ground[p, 1]
            rec[B_AREA], rec[B_GX], rec[B_GY] = a_sum, gx, gy
            rec[B_PIXELS] += n
            rec[B_ROW] += i * n  # integer sums, exact in any order
            rec[B_COL] += (j0 + j1 - 1) * n // 2
            if grip_rows[i]:
                rec[B_GRIP] = 1.0
            rec[B_RMIN] = min(rec[B_RMIN], i)
            rec[B_RMAX] = max(rec[B_RMAX], i)
            rec[B_CMIN] = min(rec[B_CMIN], j0)
            rec[B_CMAX] = max(rec[B_CMAX], j1 - 1)
            run_blob[r] = b
            if write_ids:
                for p in range(base + j0, base + j1):
                    ids_out[m, p] = b + 1
    return n_blob


@nb.njit(cache=True, nogil=True)
def _near_robot(lab: np.ndarray, row_first: np.ndarray, run_c0: np.ndarray,
                run_c1: np.ndarray, run_blob: np.ndarray, blobs: np.ndarray, first: int,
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
    for i in range(h):
        for r in range(row_first[i], row_first[i + 1]):
            b = run_blob[r]
            if not cand[b] or blobs[first + b, B_NEAR] != 0.0:
                continue
            for j in range(run_c0[r], run_c1[r]):
                if _on_edge(lab, i * w + j, i, j, h, w) and _near_runs(
                        i, j, ri, r2, h, runs_a, runs_b, runs_n):
                    blobs[first + b, B_NEAR] = 1.0
                    break


@nb.njit(cache=True, nogil=True, inline="always")
def _near_runs(i: int, j: int, ri: int, r2: float, h: int, runs_a: np.ndarray,
               runs_b: np.ndarray, runs_n: np.ndarray) -> bool:
    """Whether a ROBOT run lies within distance sqrt(r2) (at most ``ri`` rows) of (i, j)."""
    for di in range(-ri, ri + 1):
        ii = i + di
        if ii < 0 or ii >= h:
            continue
        for r in range(runs_n[ii]):
            dc = max(0, runs_a[ii, r] - j, j - runs_b[ii, r])
            if dc * dc + di * di <= r2:
                return True
    return False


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
def scan_frames(labels: np.ndarray, h: int, w: int, zones: np.ndarray, counts: np.ndarray,
                spans: np.ndarray) -> None:
    """``counts`` (but for the blob columns) and ``spans`` of arbitrary label images
    (M, H*W) by a full scan: what the renderer hands over for free, for label images that
    did not come from it. ``zones`` are the calibration's per-pixel zone bits."""
    for m in range(labels.shape[0]):
        lab = labels[m]
        cnt = counts[m]
        for k in range(cnt.shape[0]):
            cnt[k] = 0
        for i in range(h):
            lo_p, hi_p, lo_r, hi_r = w, 0, w, 0
            for j in range(w):
                p = i * w + j
                v = lab[p]
                if v != MASKED:
                    cnt[C_ACTIVE] += 1
                if v == ROBOT:
                    cnt[C_ROBOT] += 1
                    lo_r = min(lo_r, j)
                    hi_r = j + 1
                elif v >= PUCK0:
                    lo_p = min(lo_p, j)
                    hi_p = j + 1
                z = zones[p]
                if z:
                    zone_counts(v, z, cnt, 1)
            spans[m, i, 0], spans[m, i, 1] = lo_p, hi_p
            spans[m, i, 2], spans[m, i, 3] = lo_r, hi_r


_NO_IDS = np.zeros((1, 1), dtype=np.int32)  # ``ids_out`` when no blob numbers are wanted


def measure_labels(cal: Calibration, labels: np.ndarray,
                   spans: tuple[np.ndarray, np.ndarray] | None = None,
                   blobs: np.ndarray | None = None, ids: np.ndarray | None = None
                   ) -> tuple[np.ndarray, np.ndarray]:
    """The count and blob tables of label images (M, H, W) of camera ``cal``: what every
    user of the kernels needs (the sensor's percepts, blob numbers for drawings, a lone
    puck's blob areas), so they all measure alike.

    Args:
        spans: the renderer's (counts, spans) of these very images (the counts are
            completed in place); without them ``scan_frames`` finds them.
        blobs: a (>= M*H*W, N_BLOB) scratch table to reuse; a new one if it is too small.
        ids: a zero-filled (M, H, W) int32 array for each pixel's 1-based blob number.

    Returns:
        (counts, blobs): the (M, N_FIXED + 2 n_colours) count table and the blob table,
        frame m's blobs at rows ``counts[m, C_FIRST_BLOB]`` on (``counts[m, C_BLOBS]``).
    """
    m = labels.shape[0]
    npx = cal.height * cal.width
    flat = np.ascontiguousarray(labels, dtype=np.uint8).reshape(m, npx)
    if spans is None:
        counts = np.zeros((m, N_FIXED + 2 * len(cal.colours)), dtype=np.int64)
        rows = np.empty((m, cal.height, 4), dtype=np.int32)
        scan_frames(flat, cal.height, cal.width, cal.zones, counts, rows)
    else:
        counts, rows = spans
    if blobs is None or blobs.shape[0] < m * npx:
        blobs = np.empty((m * npx, N_BLOB))
    ids_out = _NO_IDS if ids is None else ids.reshape(m, npx)
    measure_frames(flat, cal.height, cal.width, cal.gripper_rows, len(cal.gripper_centre),
                   cal.flat_area, cal.flat_ground, cal.flat_has_ground, cal.camera_x,
                   cal.robot_filter_px, rows, counts, blobs, ids_out, ids is not None)
    return counts, blobs
