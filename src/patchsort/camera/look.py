"""What a render's pixels look like on a photo: the surface image (issue 22, part 3).

The label image is what the trials read, and stays as it is: a perfect colour
segmentation (SPEC 2), in which every pixel of a puck has the puck's colour and the own
hull and gripper are MASKED. A photo of the SRV-1 shows more (docs/fidelity/segment.md):
the air-hockey pucks' tops are coloured and their sides white, and the bottom of the image
is the robot's own blue gripper. The pictures made for people and learners (the viewer's
and videos' camera panel, the environment's ``rgb`` observation, ``patchsort snapshot``'s
``photo_<i>.png``) are coloured from a *surface image*: the label image with

- ``PUCK_SIDE`` on a puck pixel whose ray meets the puck's side rather than its top,
  and, when only a disc of the top is coloured (``pucks.colour_diameter``), on a FLOOR
  pixel whose ray meets a puck: the renderer drew the puck's white part there (it hides
  what lies behind) and wrote it as floor, which is how white reads;
- ``OWN_BODY`` on a masked pixel the own hull or gripper hides (inside the image circle,
  ``Calibration.visible`` false, looking down);
- ``OUTSIDE`` on a pixel outside the image circle;

every other pixel keeps its label (``draw.palette.photo_palette`` has the colours).

Top or side is decided here, after the render and only when a picture is asked for: the
trial's renderer (``render.render_frames``) is not touched, so label images stay bit for
bit and a trial pays nothing. A pixel with a puck's label shows a top exactly when its ray
meets the top plane (z = ``pucks.height``) inside a puck of that colour. Every puck lies
below that plane, so such a ray meets no puck before the top, which is why the renderer's
``_hit_cylinder`` takes the cap without testing the side; the test here is that cap test,
in the same arithmetic on the same numbers (the puck's camera-relative centre as
``render_frames`` computes it): every pixel the renderer drew a top on is a top here, and
a pixel it drew a side on is a side here unless a side hit rounded to nearer than the top
plane where two pucks' rims meet. Pucks of another colour are not tested: a pixel's label
is the colour of the puck it shows. One pass over the frame's pixels, the top test on puck
pixels only, against that colour's pucks (the puck the last top pixel showed first), the
RGB picture written in the same pass (``look_frames``): a 160 x 120 frame costs about what
the colour view's ``numpy.take`` does (``draw.palette``; 132 against 152 us measured in one
run through the environment's ``Observer.rgb``).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from patchsort.camera.calibration import Calibration
from patchsort.camera.render import _hit_cylinder, _image_box, puck_labels
from patchsort.camera.render_tables import RenderParams, RenderTables
from patchsort.labels import FLOOR, MASKED, OUTSIDE, OWN_BODY, PUCK0, PUCK_SIDE
from patchsort.world.state import WorldState


def masked_surfaces(calibration: Calibration) -> np.ndarray:
    """(H*W,) uint8: what a MASKED pixel of a render shows, by where it is: ``OUTSIDE``
    the image circle, the ``OWN_BODY`` where the own hull or gripper hides the scene
    looking down, else MASKED: above the horizon, the room beyond the table (which the
    world lacks), also where the calibration counts a ray pointing back and up as
    hidden by the hull."""
    cal = calibration
    out = np.full(cal.shape, MASKED, dtype=np.uint8)
    out[~cal.valid] = OUTSIDE
    out[cal.valid & ~cal.visible & (cal.ray[..., 2] < 0)] = OWN_BODY
    return np.ascontiguousarray(out.ravel())


@nb.njit(cache=True, nogil=True)
def _frame_pucks(lx: np.ndarray, ly: np.ndarray, puck_xy: np.ndarray, ox: float,
                 oy: float, hd: float, camx: float) -> None:
    """Camera-relative puck centres in the observer's frame, as ``render_frames`` has them."""
    c, s = math.cos(hd), math.sin(hd)
    for q in range(puck_xy.shape[0]):
        wx, wy = puck_xy[q, 0] - ox, puck_xy[q, 1] - oy
        lx[q] = c * wx + s * wy - camx
        ly[q] = -s * wx + c * wy


@nb.njit(cache=True, nogil=True)
def _white_parts(hit: np.ndarray, lab: np.ndarray, lx: np.ndarray, ly: np.ndarray,
                 ray: np.ndarray, prm: RenderParams, coef: np.ndarray) -> None:
    """``hit`` (H*W,) bool: the FLOOR pixels of label frame ``lab`` whose ray meets a puck
    (camera-relative centres ``lx``, ``ly``), drawn by the renderer over the floor as a
    puck's white part (``pucks.colour_diameter``): the nearest puck a floor pixel's ray
    meets is white there, or its label would be the puck's colour. Each puck's pixels are
    those of the renderer's image box, tested by its ``_hit_cylinder``."""
    for p in range(hit.shape[0]):
        hit[p] = False
    w = prm.width
    camh, ph, r = prm.camera_height, prm.puck_height, prm.puck_radius
    prb = math.sqrt(r * r + 0.25 * ph * ph)
    for q in range(lx.shape[0]):
        i0, i1, j0, j1 = _image_box(lx[q], ly[q], 0.5 * ph - camh, prb, prm, coef, False)
        for i in range(i0, i1):
            for j in range(j0, j1):
                p = i * w + j
                if lab[p] == FLOOR and not hit[p] and _hit_cylinder(
                        ray[p, 0], ray[p, 1], ray[p, 2], lx[q], ly[q], -camh, ph - camh,
                        r) < np.inf:
                    hit[p] = True


@nb.njit(cache=True, nogil=True)
def look_frames(codes: np.ndarray, rgb: np.ndarray, labels: np.ndarray,
                obs_pose: np.ndarray, puck_xy: np.ndarray, puck_lab: np.ndarray,
                ray: np.ndarray, masked: np.ndarray, params: np.ndarray, coef: np.ndarray,
                palette: np.ndarray, coloured: bool) -> None:
    """Surface images of label frames (M, H*W) rendered from observer poses (M, 3)
    with pucks at ``puck_xy`` drawn as ``puck_lab``: into ``codes`` (M, H*W) uint8, or,
    if ``coloured``, coloured by ``palette`` (256, 3) in the same pass into ``rgb``
    (M, H*W, 3) uint8 (the bytes of ``palette[codes]``; ``codes`` is then not written).
    ``ray``, ``params``, ``coef``: the render tables'; ``masked``: the
    ``masked_surfaces`` table. With a coloured disc on the pucks' tops
    (``params.colour_radius`` > 0), a FLOOR pixel showing a puck's white part
    (``_white_parts``) is ``PUCK_SIDE`` too.

    A puck pixel's top test is the cap test of ``render._hit_cylinder`` against the
    pucks of its colour (the module docstring). (One kernel, the test written out in
    its loop: a helper taking the arrays, even inlined, costs 100 ns a pixel.)
    """
    prm = params[0]
    camx, camh = prm.camera_x, prm.camera_height
    z0, z1 = -camh, prm.puck_height - camh
    r = prm.puck_radius
    n = puck_xy.shape[0]
    lx, ly = np.empty(n), np.empty(n)
    # the pucks by label (a counting sort): pixel of label v tests order[first[v]:first[v+1]]
    first = np.zeros(257, dtype=np.int64)
    for q in range(n):
        first[puck_lab[q] + 1] += 1
    for v in range(256):
        first[v + 1] += first[v]
    order = np.empty(n, dtype=np.int64)
    fill = first[:256].copy()
    for q in range(n):
        order[fill[puck_lab[q]]] = q
        fill[puck_lab[q]] += 1
    white = prm.colour_radius > 0.0
    hit = np.zeros(labels.shape[1] if white else 0, dtype=np.bool_)
    for m in range(labels.shape[0]):
        _frame_pucks(lx, ly, puck_xy, obs_pose[m, 0], obs_pose[m, 1], obs_pose[m, 2], camx)
        lab = labels[m]
        if white:
            _white_parts(hit, lab, lx, ly, ray, prm, coef)
        last = -1  # the puck whose top the last top pixel showed: its row neighbours' too
        for p in range(lab.shape[0]):
            v = lab[p]
            k = v
            if v == MASKED:
                k = masked[p]
            elif v >= PUCK0:
                k = PUCK_SIDE
                dx, dy, dz = ray[p, 0], ray[p, 1], ray[p, 2]
                if dz != 0.0:
                    zt = z1 if dz < 0.0 else z0
                    t = zt / dz
                    if t > 0.0:
                        if last >= 0 and puck_lab[last] == v:
                            ex, ey = t * dx - lx[last], t * dy - ly[last]
                            if ex * ex + ey * ey <= r * r:
                                k = v
                        if k != v:
                            for i in range(first[v], first[v + 1]):
                                q = order[i]
                                ex, ey = t * dx - lx[q], t * dy - ly[q]
                                if ex * ex + ey * ey <= r * r:
                                    k = v
                                    last = q
                                    break
            elif white and hit[p]:
                k = PUCK_SIDE
            if coloured:
                rgb[m, p, 0] = palette[k, 0]
                rgb[m, p, 1] = palette[k, 1]
                rgb[m, p, 2] = palette[k, 2]
            else:
                codes[m, p] = k


_NO_CODES = np.zeros((0, 0), dtype=np.uint8)
_NO_RGB = np.zeros((0, 0, 3), dtype=np.uint8)
_NO_PALETTE = np.zeros((256, 3), dtype=np.uint8)


def _arguments(tables: RenderTables, masked: np.ndarray, labels: np.ndarray,
               obs_pose: np.ndarray, puck_xy: np.ndarray, puck_colour: np.ndarray
               ) -> tuple[tuple[int, ...], tuple[np.ndarray, ...]]:
    """(the frames' shape (M, H, W), the kernels' arguments but ``out``)."""
    lab = np.asarray(labels, dtype=np.uint8)
    shape = lab.shape if lab.ndim == 3 else (1, *lab.shape)
    if shape[1:] != (tables.height, tables.width):
        raise ValueError(f"labels are {shape[2]} x {shape[1]}, the camera "
                         f"{tables.width} x {tables.height}")
    pose = np.ascontiguousarray(obs_pose, dtype=float).reshape(-1, 3)
    if len(pose) != shape[0]:
        raise ValueError(f"{shape[0]} label frames but {len(pose)} poses")
    flat = np.ascontiguousarray(lab).reshape(shape[0], -1)
    return shape, (flat, pose, np.ascontiguousarray(puck_xy, dtype=float).reshape(-1, 2),
                   puck_labels(puck_colour), tables.ray, masked, tables.param_record,
                   tables.coef)


def surfaces(tables: RenderTables, masked: np.ndarray, labels: np.ndarray,
             obs_pose: np.ndarray, puck_xy: np.ndarray, puck_colour: np.ndarray
             ) -> np.ndarray:
    """Surface images (M, H, W) uint8 of label images (M, H, W) (or one (H, W): then
    (H, W)) rendered by observers at ``obs_pose`` (M, 3) among pucks ``puck_xy`` (P, 2)
    of colour codes ``puck_colour`` (P,). ``tables`` and ``masked``: the camera's
    ``render_tables`` and ``masked_surfaces`` (``camera_for(config)`` keeps both)."""
    shape, args = _arguments(tables, masked, labels, obs_pose, puck_xy, puck_colour)
    out = np.empty((shape[0], shape[1] * shape[2]), dtype=np.uint8)
    look_frames(out, _NO_RGB, *args, _NO_PALETTE, False)  # type: ignore[arg-type, call-arg]
    return out.reshape(shape if np.ndim(labels) == 3 else shape[1:])


def photos(tables: RenderTables, masked: np.ndarray, palette: np.ndarray,
           labels: np.ndarray, obs_pose: np.ndarray, puck_xy: np.ndarray,
           puck_colour: np.ndarray) -> np.ndarray:
    """The photo-like RGB pictures (M, H, W, 3) uint8 (or one, (H, W, 3)) of label images:
    ``palette`` (256, 3) uint8 rows taken by the ``surfaces`` codes, in one pass."""
    shape, args = _arguments(tables, masked, labels, obs_pose, puck_xy, puck_colour)
    pal = np.ascontiguousarray(palette, dtype=np.uint8)
    if pal.shape != (256, 3):
        raise ValueError(f"palette: need (256, 3) uint8, got {pal.shape}")
    out = np.empty((shape[0], shape[1] * shape[2], 3), dtype=np.uint8)
    look_frames(_NO_CODES, out, *args, pal, True)  # type: ignore[arg-type, call-arg]
    return out.reshape((*shape, 3) if np.ndim(labels) == 3 else (*shape[1:], 3))


def robot_poses(state: WorldState, robots: list[int] | np.ndarray) -> np.ndarray:
    """(M, 3) poses (x, y, heading) of ``robots`` in ``state``: the observers of their
    frames."""
    idx = np.asarray(robots, dtype=np.int64)
    return np.column_stack([state.robot_xy[idx], state.robot_heading[idx]])

