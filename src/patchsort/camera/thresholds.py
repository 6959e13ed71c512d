"""The paper's colour-back-up thresholds, derived from the camera (SPEC 3).

The paper's rule: ``tau_match`` is set so that one puck wholly inside BZ exceeds it, and
``tau_no_match = 2 * tau_match`` so that a two-puck cluster wholly inside BZ exceeds it and a
single puck does not. "Wholly inside" means the puck's footprint lies within the floor area
that BZ images (the paper's figure 2 draws that area in dotted lines).

How the values are found, once per camera config: every puck placement on a fine grid of
the floor ahead is tested (by the renderer's own ray-cylinder test on the BZ rays the own
gripper does not hide) for the proportion p of BZ pixels it covers, and for whether its
footprint's rim lies on BZ's floor (seen by the paper's camera inside BZ's pixel rectangle,
``camera.zones``; for the paper's camera, inside its own). With

- ``p1_inside``: the smallest p of a single puck wholly inside BZ,
- ``p1_max``: the largest p of a single puck anywhere,
- ``p2_inside``: the smallest p of two touching pucks both wholly inside BZ (any pair
  orientation),
- ``p2_line_max``: the largest p of two touching pucks in line with the robot's axis
  (met end-on; they never fit wholly inside BZ, which images only about 6 cm of depth),

the rule holds for any tau_match in [p1_max / 2, min(p1_inside, p2_inside / 2,
p2_line_max / 2)); we take the middle of that interval. The last bound is ours: without it
a pair met end-on could never be spared (with the authors' 0.25 / 0.5 it is not either).
For the default camera and gripper (160 x 120, BZ rows 76-90, 50 columns, the pocket's ring
hiding a few pixels of BZ's last row) this gives p1_inside = 0.228, p1_max = 0.363,
p2_inside = 0.469 and p2_line_max = 0.427, so tau_match = 0.197 and tau_no_match = 0.395
(the authors' code used 0.25 / 0.5, which spares no pair met end-on here).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from patchsort.camera.calibration import Calibration
from patchsort.camera.render import cover_counts
from patchsort.camera.zones import reference_box, reference_pixel
from patchsort.config import ColourBackUpConfig, Config, ConfigError

STEP = 0.1  # cm, placement grid
RIM_POINTS = 48


@dataclass(frozen=True)
class Thresholds:
    """The derived thresholds and the evidence behind them.

    ``single_inside`` (K, 2) and ``pair_inside`` (K, 2, 2) are robot-frame puck centres of
    placements wholly inside BZ (for the tests); ``consistent`` is False if no tau can meet
    the rule (then tau_match = the largest value that keeps one puck above it).
    """

    tau_match: float
    tau_no_match: float
    p1_inside: float
    p1_max: float
    p2_inside: float
    p2_line_max: float
    single_inside: np.ndarray
    pair_inside: np.ndarray
    consistent: bool


def derive_thresholds(calib: Calibration, config: Config) -> Thresholds:
    """Derive tau_match and tau_no_match from ``calib``, the calibration of ``config``'s
    camera (``camera_for(config).thresholds`` keeps them)."""
    check_bz_floor(calib, config)
    box = reference_box(config.controller.colour_back_up)
    return _derive(calib, config.pucks.radius, config.pucks.height,
                   config.pucks.colour_radius, box)


#: farthest floor, cm ahead of or beside the camera, that BZ may image for the derivation
BZ_REACH = 40.0


def check_bz_floor(calib: Calibration, config: Config) -> None:
    """Refuse a BZ that images no floor near the robot: the derivation tests puck placements
    over the floor BZ sees, which is unbounded as BZ's rows near the horizon (row 0 of the
    paper's camera sees floor kilometres away), and BZ is meant to see what the gripper is
    about to meet. ``BZ_REACH`` is under twice the 22 cm the paper's BZ reaches; the
    derivation's cost grows with the square of the reach (about a minute at 60 cm)."""
    g = calib.ground[calib.bz]
    far = float(np.nanmax(np.abs(g))) if np.isfinite(g).any() else math.inf
    if far > BZ_REACH:
        cb = config.controller.colour_back_up
        seen = "no floor" if math.isinf(far) else f"floor {far:.0f} cm away"
        # BZ is the floor the paper's camera sees in its rows: with the paper's rows, what
        # this camera hides or sees of that floor is the camera's doing
        paper = ColourBackUpConfig()
        paper_rows = (cb.bz_row_start, cb.bz_row_end) == (paper.bz_row_start, paper.bz_row_end)
        field = "camera" if paper_rows else "controller.colour_back_up.bz_row_start"
        hint = ("the camera must see BZ's floor, 9-18 cm ahead" if paper_rows
                else "move BZ down the image")
        raise ConfigError(f"{field}: BZ (rows {cb.bz_row_start}-{cb.bz_row_end}, "
                          f"{cb.bz_width} px wide, of the paper's camera) images {seen}; it "
                          f"must image floor within {BZ_REACH:g} cm of the camera to derive "
                          f"tau_match ({hint}, or set tau_match)")


Box = tuple[float, float, float, float]


def _inside(calib: Calibration, centres: np.ndarray, radius: float, box: Box) -> np.ndarray:
    """Whether every footprint of each placement (M, n, 2) lies on BZ's floor: its rim,
    seen by the reference camera standing where this one stands, inside BZ's rectangle
    ``box`` (``zones.reference_box``; for the paper's camera its own pixel rectangle)."""
    r_lo, r_hi, c_lo, c_hi = box
    ang = np.linspace(0, 2 * np.pi, RIM_POINTS, endpoint=False)
    rim = radius * np.stack([np.cos(ang), np.sin(ang)], axis=-1)
    pts = centres[..., None, :] + rim
    row, col = reference_pixel(np.stack([pts[..., 0] - calib.camera_x, pts[..., 1]], axis=-1))
    with np.errstate(invalid="ignore"):
        ok = (row >= r_lo) & (row <= r_hi) & (col >= c_lo) & (col <= c_hi)
    return np.asarray(ok.all(axis=(-1, -2)))


def _coverage(calib: Calibration, centres: np.ndarray, radius: float, height: float,
              colour_radius: float = 0.0) -> np.ndarray:
    """Proportion of BZ's pixels that pucks at ``centres`` (M, n, 2) cover with their colour
    (all of a puck, or only its top's disc of ``colour_radius`` > 0); pixels the own
    gripper hides count in BZ but never show a puck (as the code's hidden pixels)."""
    seen = calib.visible.ravel()[calib.bz_index]
    rays = np.ascontiguousarray(calib.ray.reshape(-1, 3)[calib.bz_index[seen]])
    rel = np.ascontiguousarray(centres - (calib.camera_x, 0.0))
    h = calib.camera_height
    return cover_counts(rays, rel, radius, -h, height - h, colour_radius) / len(calib.bz_index)


def _derive(calib: Calibration, radius: float, height: float, colour_radius: float,
            box: Box) -> Thresholds:
    g = calib.ground[calib.bz]
    x0, x1 = float(np.nanmin(g[:, 0])), float(np.nanmax(g[:, 0]))
    y1 = float(np.nanmax(np.abs(g[:, 1])))
    near = calib.camera_x + (x0 - calib.camera_x) * (1 - height / calib.camera_height)
    # single pucks anywhere they can touch BZ
    xs = np.arange(near - radius - 0.5, x1 + radius + 0.5, 2 * STEP)
    ys = np.arange(-(y1 + radius + 0.5), y1 + radius + 0.5 + 1e-9, 2 * STEP)
    grid = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 1, 2)
    def cover(centres: np.ndarray) -> np.ndarray:
        return _coverage(calib, centres, radius, height, colour_radius)

    p1_max = float(cover(grid).max())
    # single pucks wholly inside
    xs = np.arange(x0 + radius - 0.5, x1 - radius + 0.5, STEP)
    ys = np.arange(-y1, y1 + 1e-9, STEP)
    grid = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 1, 2)
    single = grid[_inside(calib, grid, radius, box)] if len(grid) else grid
    p1_in = float(cover(single).min()) if len(single) else math.nan
    pair = _pairs_inside(calib, x0, x1, y1, radius, box)
    p2_in = float(cover(pair).min()) if len(pair) else math.nan
    p2_line = _best_line_pair(calib, near, x1, radius, height, colour_radius)
    lo = p1_max / 2
    hi = min(v for v in (p1_in, p2_in / 2, p2_line / 2, 1.0) if not math.isnan(v))
    consistent = lo < hi and not math.isnan(p1_in)
    tau = 0.5 * (lo + hi) if consistent else hi * (1 - 1e-6)
    return Thresholds(tau, min(1.0, 2 * tau), p1_in, p1_max, p2_in, p2_line,
                      single.reshape(-1, 2), pair.reshape(-1, 2, 2), consistent)


def _best_line_pair(calib: Calibration, near: float, x1: float, radius: float,
                    height: float, colour_radius: float = 0.0) -> float:
    """The largest BZ proportion two touching pucks in line with the robot's axis (met
    end-on) can cover: tau_no_match must stay below it for such a pair to be spared."""
    xs = np.arange(near - radius, x1 + radius + 1e-9, STEP)
    ys = np.arange(-1.0, 1.0 + 1e-9, 0.25)
    mid = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 2)
    off = np.array([radius, 0.0])
    pairs = np.stack([mid - off, mid + off], axis=1)
    if not len(pairs):
        return math.nan
    return float(_coverage(calib, pairs, radius, height, colour_radius).max())


def _pairs_inside(calib: Calibration, x0: float, x1: float, y1: float, radius: float,
                  box: Box) -> np.ndarray:
    """Placements of two touching pucks (M, 2, 2) with both footprints inside BZ."""
    xs = np.arange(x0, x1 + 1e-9, STEP)
    ys = np.arange(-min(y1, 1.0), min(y1, 1.0) + 1e-9, 0.25)
    mid = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 2)
    found = []
    for phi in np.radians(np.arange(0.0, 180.0, 7.5)):
        off = radius * np.array([math.cos(phi), math.sin(phi)])
        pairs = np.stack([mid - off, mid + off], axis=1)
        found.append(pairs[_inside(calib, pairs, radius, box)])
    return np.concatenate(found) if found else np.zeros((0, 2, 2))
