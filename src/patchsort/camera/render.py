"""Label rendering: every robot's camera view of one world snapshot, in one compiled call.

Each pixel's ray (fixed in the robot frame, from the calibration) is cast into the 3-D scene:
the floor, puck cylinders, other robots' boxes (hull and the gripper's sides) and the
table's rim, an opaque wall of ``wall_height``; beyond the rim, and the floor outside the
table, is WALL.
The observer's own hull and gripper mask the pixels they hide (static, from the calibration);
the gripper's hole shows a puck it holds.

How it is fast (SPEC asks for a frame to cost little more than touching its pixels once):

- The background is one pass over static per-pixel tables: masked pixels are known in
  advance; a floor ray whose ground point is nearer than the camera's distance to the rim is
  FLOOR without a test, one farther than the table's diameter is WALL; the others are
  tested against the rim by tiles of nearby ground points (a tile wholly inside or
  outside needs one test), pixel by pixel only across the rim.
- The counts the percept needs (zone, BZ, gripper, ROBOT and active pixels) are kept as
  pixels are written, from static per-pixel zone bits, so nothing rescans the frame.
- Frames can be rendered in parallel threads (``numba.prange`` over observers; each frame
  has its own rows of the depth buffer, so the bytes do not depend on the thread count).
  A trial runs one thread unless ``PATCHSORT_THREADS`` asks for more (``camera.threads``:
  threads oversubscribe a busy machine); experiment workers always run one, one trial per
  core. The depth buffer is never cleared: a depth is read only where an object was drawn.
- Objects are *drawn*, not searched for: each puck and robot is culled by the field of view
  from its bounding sphere, and only the pixels of its image's bounding box are ray-tested
  (depth-buffered, so robots occlude pucks and each other). The box is exact geometry: the
  annular sector of the image that holds the object's bounding cone. ``brute=True`` tests
  every object at every pixel and the rim at every floor pixel: the oracle the tests
  compare against.
"""

from __future__ import annotations

import math
from typing import Any

import numba as nb
import numpy as np

from patchsort.camera import measure as ms
from patchsort.camera.calibration import Z_WALL_L, Z_WALL_R
from patchsort.camera.render_tables import KIND_MASKED, RenderParams, RenderTables, Tiles
from patchsort.labels import FLOOR, MASKED, PUCK0, PUCK_WHITE, ROBOT, WALL

TILE_EPS = 1e-9  # relative slack of the tile tests, far above the rounding of the test


@nb.njit(cache=True, nogil=True, inline="always")
def _wall_distance(x: float, y: float, end_centre: float, end_radius: float,
                   core_y: float) -> float:
    """``world.arena.wall_distance`` of the rounded rectangle (the stadium: core_y = 0)."""
    qx = abs(x) - end_centre
    qy = abs(y) - core_y
    dx = qx if qx > 0.0 else 0.0
    dy = qy if qy > 0.0 else 0.0
    inside = min(max(qx, qy), 0.0)  # 0 beyond the core rectangle, always on the stadium
    return end_radius - math.sqrt(dx * dx + dy * dy) - inside


@nb.njit(cache=True, nogil=True)
def _exit_distance(x: float, y: float, ux: float, uy: float, c: float, r: float,
                   cy: float) -> float:
    """Horizontal distance from an inside point along unit (ux, uy) to the rim: the rounded
    rectangle of corner circles at (+-c, +-cy), radius r (the stadium: cy = 0)."""
    best = 1e30
    # the two long straight sides y = +-(cy + r), for |x| <= c
    if uy != 0.0:
        for side in (cy + r, -cy - r):
            s = (side - y) / uy
            if s >= 0.0 and abs(x + s * ux) <= c and s < best:
                best = s
    # the square's two other sides x = +-(c + r), for |y| <= cy (the stadium has none)
    if ux != 0.0 and cy > 0.0:
        for side in (c + r, -c - r):
            s = (side - x) / ux
            if s >= 0.0 and abs(y + s * uy) <= cy and s < best:
                best = s
    # the corner circles, only their outer quarters (the stadium's two ends: outer halves)
    for cx in (c, -c):
        for k in range(2 if cy > 0.0 else 1):
            ccy = cy if k == 0 else -cy
            ox, oy = x - cx, y - ccy
            b = ox * ux + oy * uy
            q = ox * ox + oy * oy - r * r
            disc = b * b - q
            if disc >= 0.0:
                s = -b + math.sqrt(disc)
                px, py = x + s * ux, y + s * uy
                if (s >= 0.0 and (px - cx) * cx >= 0.0 and (py - ccy) * ccy >= 0.0
                        and s < best):
                    best = s
    return best


@nb.njit(cache=True, nogil=True, inline="always")
def _radius(theta: float, prm: RenderParams, coef: np.ndarray) -> float:
    u = theta - prm.theta0
    r = 0.0
    for i in range(coef.shape[0] - 1, -1, -1):
        r = r * u + coef[i]
    return r


_AXES = ((0.0, 1.0), (1.0, 0.0), (0.0, -1.0), (-1.0, 0.0))  # (sin, cos) of 0, 90, 180, 270


@nb.njit(cache=True, nogil=True)
def _image_box(cx: float, cy: float, cz: float, rb: float, prm: RenderParams,
               coef: np.ndarray, brute: bool) -> tuple[int, int, int, int]:
    """Pixel box (r0, r1, c0, c1), half-open, holding the image of a sphere (camera-relative
    robot-frame centre, radius ``rb``); empty if the sphere is outside the field of view.

    The sphere's directions lie within angle alpha of its centre's direction, so their
    off-axis angles lie in [theta_c - alpha, theta_c + alpha] and their azimuths within
    asin(sin alpha / sin theta_c) of the centre's: the image lies in that annular sector of
    the (radially monotonic) lens, whose box is exact arithmetic, no sampling. (The box
    has half a pixel of margin, so it may be bounded in any way that is exact up to
    rounding.)
    """
    h, w = prm.height, prm.width
    dist = math.sqrt(cx * cx + cy * cy + cz * cz)
    if brute or dist <= rb:
        return 0, h, 0, w
    sp, cp = prm.sin_pitch, prm.cos_pitch
    xc = -cy
    yc = -sp * cx - cp * cz
    zc = cp * cx - sp * cz
    alpha = math.asin(rb / dist)
    rho = math.sqrt(xc * xc + yc * yc)
    theta_c = math.atan2(rho, zc)
    tmax = prm.theta_max
    if theta_c - alpha > tmax:
        return 0, 0, 0, 0
    r1 = _radius(min(theta_c + alpha, tmax), prm, coef)
    # the sector's mid direction (sin, cos of phi_c) and half-width dphi (sin, cos): no
    # trigonometry, as sin(alpha) = rb / dist and sin(theta_c) = rho / dist
    if theta_c <= alpha:  # the cone holds the optical axis: a disc round the centre
        r0 = 0.0
        s_c, c_c, s_d, c_d = 0.0, 1.0, 0.0, -1.0
    else:
        r0 = _radius(theta_c - alpha, prm, coef)
        s_c, c_c = yc / rho, xc / rho
        q = rb / rho
        s_d, c_d = (q, math.sqrt(1.0 - q * q)) if q < 1.0 else (0.0, -1.0)
    lo_a, hi_a, lo_b, hi_b = 1e30, -1e30, 1e30, -1e30
    # corners of the sector, then its outer arc's extremes along the image axes
    for k in range(8):
        if k < 4:
            rr = r0 if k < 2 else r1
            sg = -1.0 if k % 2 == 0 else 1.0  # phi_c -+ dphi
            sn, cs = s_c * c_d + sg * c_c * s_d, c_c * c_d - sg * s_c * s_d
        else:
            sn, cs = _AXES[k - 4]
            if sn * s_c + cs * c_c < c_d:  # more than dphi off the mid direction
                continue
            rr = r1
        a, b = rr * sn, rr * cs
        lo_a, hi_a = min(lo_a, a), max(hi_a, a)
        lo_b, hi_b = min(lo_b, b), max(hi_b, b)
    c, d, e = prm.c, prm.d, prm.e
    # the affine part maps the (a, b) box; bound it by its four corners
    rlo, rhi, clo, chi = 1e30, -1e30, 1e30, -1e30
    for a in (lo_a, hi_a):
        for b in (lo_b, hi_b):
            row, col = c * a + d * b, e * a + b
            rlo, rhi = min(rlo, row), max(rhi, row)
            clo, chi = min(clo, col), max(chi, col)
    m = 0.5
    i0 = max(0, int(math.ceil(rlo + prm.row0 - m)))
    i1 = min(h, int(math.floor(rhi + prm.row0 + m)) + 1)
    j0 = max(0, int(math.ceil(clo + prm.col0 - m)))
    j1 = min(w, int(math.floor(chi + prm.col0 + m)) + 1)
    if i0 >= i1 or j0 >= j1:
        return 0, 0, 0, 0
    return i0, i1, j0, j1


@nb.njit(cache=True, nogil=True, inline="always")
def _hit_cylinder(dx: float, dy: float, dz: float, cx: float, cy: float, z0: float,
                  z1: float, r: float) -> float:
    """Distance along a unit ray from the camera to a vertical cylinder (inf if missed);
    centre (cx, cy) and heights z0..z1 relative to the camera.

    A ray through the cap facing it (top when descending) enters there: it can reach the
    side only beyond the cap's plane, so the side is not tested then (up to rounding at the
    rim, where both distances agree to the last bits)."""
    if dz != 0.0:
        zt = z1 if dz < 0.0 else z0
        t = zt / dz
        if t > 0.0:
            ex, ey = t * dx - cx, t * dy - cy
            if ex * ex + ey * ey <= r * r:
                return t
    best = np.inf
    a = dx * dx + dy * dy
    if a > 0.0:
        b = dx * cx + dy * cy
        q = cx * cx + cy * cy - r * r
        disc = b * b - a * q
        if disc >= 0.0:
            t = (b - math.sqrt(disc)) / a
            if t > 0.0 and t < best:
                z = t * dz
                if z0 <= z <= z1:
                    best = t
    return best


@nb.njit(cache=True, nogil=True, inline="always")
def _on_disc(dx: float, dy: float, dz: float, t: float, cx: float, cy: float, z1: float,
             rc: float) -> bool:
    """Whether the hit at distance t of ``_hit_cylinder`` (same arguments) lies on the top's
    coloured disc of radius ``rc``: the hit is the top's (t is its very quotient z1 / dz)
    and within rc of the axis (the same arithmetic as the cap test)."""
    if dz >= 0.0 or t != z1 / dz:
        return False
    ex, ey = t * dx - cx, t * dy - cy
    return ex * ex + ey * ey <= rc * rc


@nb.njit(cache=True, nogil=True, inline="always")
def _slab(o: float, d: float, lo: float, hi: float, tn: float, tf: float
          ) -> tuple[float, float]:
    if d == 0.0:
        if o < lo or o > hi:
            return 1.0, 0.0  # empty
        return tn, tf
    inv = 1.0 / d
    t0 = (lo - o) * inv
    t1 = (hi - o) * inv
    if t0 > t1:
        t0, t1 = t1, t0
    return max(tn, t0), min(tf, t1)


@nb.njit(cache=True, nogil=True, inline="always")
def _hit_box(ox: float, oy: float, oz: float, dx: float, dy: float, dz: float,
             box: np.ndarray) -> float:
    """Slab test: distance along a unit ray from o to box (x0, y0, x1, y1, z0, z1)."""
    tn, tf = _slab(ox, dx, box[0], box[2], 0.0, np.inf)
    if tn > tf:
        return np.inf
    tn, tf = _slab(oy, dy, box[1], box[3], tn, tf)
    if tn > tf:
        return np.inf
    tn, tf = _slab(oz, dz, box[4], box[5], tn, tf)
    if tn > tf:
        return np.inf
    return tn


@nb.njit(cache=True, nogil=True, inline="always")
def _is_wall(x: float, y: float, ox: float, oy: float, c: float, s: float, ec: float,
             er: float, ey: float) -> bool:
    """Whether the ground point (x, y) of the robot frame at pose (ox, oy, c, s) lies on or
    outside the table's rim."""
    return _wall_distance(ox + c * x - s * y, oy + s * x + c * y, ec, er, ey) <= 0.0


@nb.njit(cache=True, nogil=True, inline="always")
def _wall(lab: np.ndarray, p: int, zones: np.ndarray, cnt: np.ndarray) -> None:
    """Write WALL at pixel p, counting it in the wall zones."""
    lab[p] = WALL
    z = zones[p]
    if z & Z_WALL_L:
        cnt[ms.C_WALL_L] += 1
    if z & Z_WALL_R:
        cnt[ms.C_WALL_R] += 1


@nb.njit(cache=True, nogil=True)
def _floor_walls(lab: np.ndarray, ox: float, oy: float, c: float, s: float, safe: float,
                 tiles: Tiles, grho: np.ndarray, ground: np.ndarray, zones: np.ndarray,
                 prm: RenderParams, cnt: np.ndarray) -> None:
    """WALL on the floor rays whose ground point lies beyond the rim, for a camera inside
    the table (``safe`` >= 0), tile by tile: the same labels as ``_floor_walls_pixels``.

    The table is convex, so from a camera inside it a ground point farther than the
    table's diameter (plus a hair) is outside it: those pixels are WALL without a test. A
    tile's ground points lie within ``radius`` of its centre and ``_wall_distance`` is
    1-Lipschitz, so a tile whose centre is farther than radius + eps inside the table is all
    FLOOR, farther outside all WALL (and then beyond ``safe`` too); only the tiles across the
    rim are tested pixel by pixel, with the very test of ``_floor_walls_pixels``.
    """
    ec, er, ey = prm.end_centre, prm.end_radius, prm.core_y
    start, pix, centre, radius, reach, wall_n, beyond = tiles
    for k in range(beyond.shape[0]):
        _wall(lab, beyond[k], zones, cnt)
    for t in range(radius.shape[0]):
        if reach[t] < safe:  # tiles are ordered by their farthest ground point
            break
        tx, ty = centre[t, 0], centre[t, 1]
        f = _wall_distance(ox + c * tx - s * ty, oy + s * tx + c * ty, ec, er, ey)
        margin = radius[t] + TILE_EPS * (1.0 + reach[t] + abs(ox) + abs(oy))
        if f > margin:
            continue
        if f < -margin:
            for k in range(start[t], start[t + 1]):
                lab[pix[k]] = WALL
            cnt[ms.C_WALL_L] += wall_n[t, 0]
            cnt[ms.C_WALL_R] += wall_n[t, 1]
            continue
        for k in range(start[t], start[t + 1]):
            p = pix[k]
            if grho[p] >= safe and _is_wall(ground[p, 0], ground[p, 1], ox, oy, c, s, ec, er, ey):
                _wall(lab, p, zones, cnt)


@nb.njit(cache=True, nogil=True)
def _floor_walls_pixels(lab: np.ndarray, ox: float, oy: float, c: float, s: float,
                        safe: float, far_order: np.ndarray, grho: np.ndarray,
                        ground: np.ndarray, zones: np.ndarray, prm: RenderParams,
                        cnt: np.ndarray) -> None:
    """``_floor_walls`` pixel by pixel (the oracle of the tiles): floor rays are visited
    from the farthest ground point inward, while it lies beyond the camera's distance
    ``safe`` to the rim (nearer ones are inside the table)."""
    ec, er, ey = prm.end_centre, prm.end_radius, prm.core_y
    for k in range(far_order.shape[0]):
        p = far_order[k]
        if grho[p] < safe:
            break
        if _is_wall(ground[p, 0], ground[p, 1], ox, oy, c, s, ec, er, ey):
            _wall(lab, p, zones, cnt)


@nb.njit(cache=True, nogil=True)
def _background(lab: np.ndarray, ox: float, oy: float, c: float, s: float, base: np.ndarray,
                far_order: np.ndarray, tiles: Tiles, up_index: np.ndarray, ray: np.ndarray,
                ground: np.ndarray, grho: np.ndarray, zones: np.ndarray, prm: RenderParams,
                brute: bool, cnt: np.ndarray) -> None:
    """Floor, wall and masked pixels of one frame; sets the unmasked and wall-zone counts.

    ``base`` is FLOOR on floor rays and MASKED elsewhere; floor rays beyond the rim become
    WALL (``_floor_walls``; ``brute``: pixel by pixel); ``up_index`` are rays that may hit
    the rim from below its top.
    """
    ec, er, ey, wh = prm.end_centre, prm.end_radius, prm.core_y, prm.wall_height
    camx = ox + c * prm.camera_x
    camy = oy + s * prm.camera_x
    safe = _wall_distance(camx, camy, ec, er, ey)
    for p in range(base.shape[0]):  # (an explicit loop: numba's slice copy is 10x slower)
        lab[p] = base[p]
    for k in range(cnt.shape[0]):
        cnt[k] = 0
    cnt[ms.C_ACTIVE] = far_order.shape[0]
    if brute or safe < 0.0:
        _floor_walls_pixels(lab, ox, oy, c, s, safe, far_order, grho, ground, zones, prm, cnt)
    else:
        _floor_walls(lab, ox, oy, c, s, safe, tiles, grho, ground, zones, prm, cnt)
    for k in range(up_index.shape[0]):
        p = up_index[k]
        rx, ry, rz = ray[p, 0], ray[p, 1], ray[p, 2]
        hn = math.sqrt(rx * rx + ry * ry)
        if hn > 0.0 and safe > 0.0:
            ux, uy = (c * rx - s * ry) / hn, (s * rx + c * ry) / hn
            d = _exit_distance(camx, camy, ux, uy, ec, er, ey)
            if prm.camera_height + d * rz / hn <= wh:
                _wall(lab, p, zones, cnt)
                cnt[ms.C_ACTIVE] += 1


@nb.njit(cache=True, nogil=True, inline="always")
def _put(lab: np.ndarray, p: int, value: int, zones: np.ndarray, cnt: np.ndarray) -> None:
    """Write an object label, keeping the frame's count row ``cnt`` up to date."""
    old = lab[p]
    if old == MASKED:
        cnt[ms.C_ACTIVE] += 1
    elif old == ROBOT:
        cnt[ms.C_ROBOT] -= 1
    if value == ROBOT:
        cnt[ms.C_ROBOT] += 1
    lab[p] = value
    z = zones[p]
    if z:
        ms.zone_counts(old, z, cnt, -1)
        ms.zone_counts(value, z, cnt, 1)


@nb.njit(cache=True, nogil=True, inline="always")
def _nearer(t: float, old: int, d: float) -> bool:
    """Whether a hit at distance t is drawn over the pixel's label ``old``: the depth ``d``
    is only meaningful where an object was drawn (the buffer is never cleared)."""
    return t < np.inf and (t < d or (old != ROBOT and old < PUCK0))


@nb.njit(cache=True, nogil=True, parallel=True)
def render_frames(out: np.ndarray, obs_pose: np.ndarray, obs_self: np.ndarray,
                  puck_xy: np.ndarray, puck_lab: np.ndarray, robot_pose: np.ndarray,
                  boxes: np.ndarray, spheres: np.ndarray, kind: np.ndarray,
                  base: np.ndarray, far_order: np.ndarray, tiles: Tiles, up_index: np.ndarray,
                  ray: np.ndarray, ground: np.ndarray, grho: np.ndarray, zones: np.ndarray,
                  params: np.ndarray, coef: np.ndarray, brute: bool, counts: np.ndarray,
                  spans: np.ndarray, depth: np.ndarray) -> None:
    """Render label frames ``out`` (M, H*W) for M observer poses (x, y, heading).

    ``obs_self[m]`` is the index in ``robot_pose`` of observer m's own body (not drawn), or
    -1. ``boxes`` (B, 6) are a robot's solid parts in its frame: x0, y0, x1, y1, z0, z1;
    ``spheres`` (B, 4) their bounding spheres (centre x, y, z and radius). ``kind``,
    ``base``, ``far_order``, ``tiles``, ``up_index`` and ``zones`` are the static pixel
    tables of ``render_tables.RenderTables``, ``params`` its ``param_record`` (the inner
    kernels take its one record, read by the names of ``RenderParams``). Also fills
    ``counts`` (M, N_FIXED + 2 n_colours): the count columns of ``camera.measure`` (zone,
    BZ, gripper, ROBOT and unmasked pixel counts; the blob columns are left to it), and
    ``spans`` (M, H, 4): per row the column range [lo, hi) holding every puck pixel, then
    every ROBOT pixel, so the measurements need not scan the whole frame. ``depth``
    (M, H*W) is scratch space, never cleared: a pixel's depth is read only where this frame
    has drawn an object (``_nearer``).

    With a coloured disc (``colour_radius`` > 0, ``pucks.colour_diameter``) a puck pixel
    whose hit is not on the disc is drawn as ``PUCK_WHITE``, depth-tested like the puck's
    colour (so it hides what lies behind it and robots in front hide it), counted in no
    zone, and written as FLOOR once the frame is drawn: white reads as floor. Without one,
    no pixel takes that branch.
    """
    top = params[0]
    h, w = top.height, top.width
    camx, camh = top.camera_x, top.camera_height
    pr, ph = top.puck_radius, top.puck_height
    rc = top.colour_radius
    white = rc > 0.0
    prb = math.sqrt(pr * pr + 0.25 * ph * ph)
    for m in nb.prange(out.shape[0]):  # frames are independent: one thread each
        # the RenderParams record, taken here: numba 0.68 cannot hand a record variable
        # from outside into a parallel loop's body
        prm = params[0]
        dep = depth[m]
        lab = out[m]
        sp = spans[m]
        cnt = counts[m]
        ox, oy, hd = obs_pose[m, 0], obs_pose[m, 1], obs_pose[m, 2]
        c, s = math.cos(hd), math.sin(hd)
        _background(lab, ox, oy, c, s, base, far_order, tiles, up_index, ray, ground, grho,
                    zones, prm, brute, cnt)
        for i in range(h):
            sp[i, 0] = w
            sp[i, 1] = 0
            sp[i, 2] = w
            sp[i, 3] = 0
        for q in range(puck_xy.shape[0]):
            wx, wy = puck_xy[q, 0] - ox, puck_xy[q, 1] - oy
            lx = c * wx + s * wy - camx
            ly = -s * wx + c * wy
            i0, i1, j0, j1 = _image_box(lx, ly, 0.5 * ph - camh, prb, prm, coef, brute)
            lq = puck_lab[q]
            # a ray meets the puck at a horizontal distance s in [d - r, d + r] and a height
            # z in [0, ph], so its ground point lies at s * camh / (camh - z) from the camera
            d = math.sqrt(lx * lx + ly * ly)
            g_lo = d - pr
            g_hi = (d + pr) * camh / (camh - ph) if camh > ph else np.inf
            if brute:
                g_lo, g_hi = -np.inf, np.inf
            bounded = g_hi < np.inf  # then masked pixels (grho = inf) fail the range test
            for i in range(i0, i1):
                row = i * w
                for j in range(j0, j1):
                    p = row + j
                    g = grho[p]
                    if bounded:
                        if g < g_lo or g > g_hi:
                            continue
                    elif kind[p] == KIND_MASKED or g < g_lo:
                        continue
                    t = _hit_cylinder(ray[p, 0], ray[p, 1], ray[p, 2], lx, ly, -camh,
                                      ph - camh, pr)
                    if _nearer(t, lab[p], dep[p]):
                        dep[p] = t
                        if white and not _on_disc(ray[p, 0], ray[p, 1], ray[p, 2], t, lx,
                                                  ly, ph - camh, rc):
                            _put(lab, p, PUCK_WHITE, zones, cnt)
                        else:
                            _put(lab, p, lq, zones, cnt)
                        sp[i, 0] = min(sp[i, 0], j)
                        sp[i, 1] = max(sp[i, 1], j + 1)
        for r in range(robot_pose.shape[0]):
            if r == obs_self[m]:
                continue
            wx, wy = robot_pose[r, 0] - ox, robot_pose[r, 1] - oy
            lx = c * wx + s * wy  # other robot's centre in the observer's frame
            ly = -s * wx + c * wy
            psi = robot_pose[r, 2] - hd
            cj, sj = math.cos(psi), math.sin(psi)
            # camera in the other robot's frame
            ex, ey = camx - lx, -ly
            o_x, o_y = cj * ex + sj * ey, -sj * ex + cj * ey
            for b in range(boxes.shape[0]):  # hull and arms, each bounded on its own
                sx, sy = spheres[b, 0], spheres[b, 1]
                i0, i1, j0, j1 = _image_box(lx + cj * sx - sj * sy - camx,
                                            ly + sj * sx + cj * sy, spheres[b, 2] - camh,
                                            spheres[b, 3], prm, coef, brute)
                box = boxes[b]
                for i in range(i0, i1):
                    row = i * w
                    for j in range(j0, j1):
                        p = row + j
                        if kind[p] == KIND_MASKED:
                            continue
                        rx, ry = ray[p, 0], ray[p, 1]
                        t = _hit_box(o_x, o_y, camh, cj * rx + sj * ry, -sj * rx + cj * ry,
                                     ray[p, 2], box)
                        if _nearer(t, lab[p], dep[p]):
                            dep[p] = t
                            _put(lab, p, ROBOT, zones, cnt)
                            sp[i, 2] = min(sp[i, 2], j)
                            sp[i, 3] = max(sp[i, 3], j + 1)
        if white:  # the pucks' white parts read as floor (their counts already do)
            for i in range(h):
                row = i * w
                for j in range(sp[i, 0], sp[i, 1]):
                    if lab[row + j] == PUCK_WHITE:
                        lab[row + j] = FLOOR


@nb.njit(cache=True, nogil=True)
def cover_counts(ray: np.ndarray, centres: np.ndarray, r: float, z0: float,
                 z1: float, rc: float = 0.0) -> np.ndarray:
    """For each configuration m, how many of the rays (K, 3) show one of its pucks'
    colour: hit any of its pucks, or with a coloured disc of radius ``rc`` > 0
    (``pucks.colour_diameter``), whose nearest puck hit lies on that puck's disc.

    ``centres`` (M, n, 2) are camera-relative puck centres in the robot frame; z0..z1 the
    pucks' heights relative to the camera. The same hit test as ``render_frames``, for the
    calibration's threshold search over many puck placements.
    """
    out = np.zeros(centres.shape[0], dtype=np.int64)
    for m in range(centres.shape[0]):
        n = 0
        if rc > 0.0:
            for k in range(ray.shape[0]):
                best, near = np.inf, -1
                for q in range(centres.shape[1]):
                    t = _hit_cylinder(ray[k, 0], ray[k, 1], ray[k, 2], centres[m, q, 0],
                                      centres[m, q, 1], z0, z1, r)
                    if t < best:
                        best, near = t, q
                if near >= 0 and _on_disc(ray[k, 0], ray[k, 1], ray[k, 2], best,
                                          centres[m, near, 0], centres[m, near, 1], z1, rc):
                    n += 1
            out[m] = n
            continue
        for k in range(ray.shape[0]):
            for q in range(centres.shape[1]):
                t = _hit_cylinder(ray[k, 0], ray[k, 1], ray[k, 2], centres[m, q, 0],
                                  centres[m, q, 1], z0, z1, r)
                if t < np.inf:
                    n += 1
                    break
        out[m] = n
    return out


def render_labels(tables: RenderTables, obs_pose: np.ndarray, obs_self: np.ndarray,
                  puck_xy: np.ndarray, puck_colour: np.ndarray, robot_pose: np.ndarray,
                  *, brute: bool = False, out: np.ndarray | None = None,
                  counts: np.ndarray | None = None, spans: np.ndarray | None = None,
                  depth: np.ndarray | None = None) -> np.ndarray:
    """Label images (M, H, W) uint8 of M observers (x, y, heading) in one scene.

    Args:
        tables: the camera's render tables (``camera_for(config).render_tables``).
        obs_pose: (M, 3) observer poses; ``obs_self`` (M,) their index in ``robot_pose``
            (their own body is not drawn), or -1.
        puck_xy, puck_colour: (P, 2) centres and (P,) colour codes.
        robot_pose: (N, 3) robots drawn as obstacles.
        brute: test every object at every pixel and the rim at every floor pixel (the
            oracle of the culling and of the tiles).
        out: optional (M, H, W) uint8 array to render into.
        counts, spans: optional (M, N_FIXED + 2 n_colours) int64 and (M, H, 4) int32
            arrays for the counts and object spans of ``render_frames`` (for
            ``camera.measure``).
        depth: optional (M, H*W) float scratch array (kept by callers that render often).
    """
    t = tables
    m = len(obs_pose)
    npx = t.height * t.width
    if out is None:
        out = np.empty((m, t.height, t.width), dtype=np.uint8)
    if counts is None:
        counts = np.empty((m, ms.N_FIXED + 2 * t.n_colours), dtype=np.int64)
    if spans is None:
        spans = np.empty((m, t.height, 4), dtype=np.int32)
    if depth is None or depth.shape != (m, npx):
        depth = np.empty((m, npx))
    # (mypy counts the starred static tables as too many arguments)
    render_frames(out.reshape(m, npx),  # type: ignore[call-arg]
                  np.ascontiguousarray(obs_pose, dtype=float).reshape(-1, 3),
                  np.ascontiguousarray(obs_self, dtype=np.int64),
                  np.ascontiguousarray(puck_xy, dtype=float).reshape(-1, 2),
                  puck_labels(puck_colour),
                  np.ascontiguousarray(robot_pose, dtype=float).reshape(-1, 3),
                  *static_args(t), brute, counts, spans, depth)
    return out


def puck_labels(puck_colour: np.ndarray) -> np.ndarray:
    """The label (uint8) each puck is drawn with, from its colour code."""
    return (np.asarray(puck_colour) + PUCK0).astype(np.uint8)


def static_args(tables: RenderTables) -> tuple[Any, ...]:
    """``render_frames``' arguments that are the camera's static tables, in its order (a
    caller that renders every step keeps this tuple)."""
    t = tables
    return (t.boxes, t.spheres, t.kind, t.base, t.far_order, t.tiles, t.up_index, t.ray,
            t.ground, t.grho, t.zones, t.param_record, t.coef)
