"""Segmentation study: colour segmentation of the SRV-1 grid photos against the known grid
(issue 22, part 2).

The real data are not part of this repository (the authors' repository carries no
licence). Point the script at the folder holding one sub-directory per robot (113..116)
with the authors' ``grid_<W>x<H>.jpg``, ``phase1_<W>x<H>.csv`` and
``gripperBody_<W>x<H>.png`` / ``gripperHole_<W>x<H>.png``
(BOTSlab/PuckSwarm ``data/srv1/grid_calib/192.168.0.11{3,4,5,6}``):

    python studies/segment_study.py /path/to/srv1_grid_calib [--res 160x120 320x240 640x480]
        [--model-out photos.toml] [--fit origin offset] [--pucks] [--out docs/fidelity]
        [--no-figures]

What the photos hold (read, not remembered): a 4 x 7 grid of air-hockey pucks, white sides
and red or green tops, at floor points 10.16 cm apart (``phase1_*.csv``: columns xi, yi,
Xr, Yr: the clicked image position and the floor point in the robot frame, camera at the
origin, ``src/sensors/GridCalibration.java`` lines 30-33 and 77-81); its line 25, floor
(5.08, 0), is the puck held in the gripper; the last two lines (2.54, +-3.175) are not
pucks. The colours are a checkerboard, read by eye off the 640 x 480 photos of the four
robots: the puck of grid row r (0 = farthest) and column c is green when r + c is even.

Per robot, leave one robot out: a colour model is fitted (``fit_colour_model``) to the
other three robots' photos with these example pixels, and the held-out robot's photo is
segmented with it (default camera of that resolution) and measured by the sensor:

- puck colours: the pixels within 1 px (at 160 x 120, scaled) of the clicked centres of
  the grid's three nearer rows (the farthest pucks are 2-3 px wide: their pixels mix);
- floor: pixels whose ground point (default calibration) lies among the grid, X in
  [3, 30] and |Y| <= 33 cm, more than 5.5 cm from every puck centre, outside the
  authors' gripper masks;
- wall: the table's black rim, rows 54-55 and columns 40-119 (at 160 x 120, scaled; read
  off the four photos by eye: inside the rim's band on each).

A grid puck is found when a blob of its colour has its centre within 3 px (scaled) of the
clicked position; blobs are measured on a copy whose gripper sample is blanked, since a
laden robot's percept keeps only blobs above its gripper rows, which would drop the two
nearest pucks by design (the carried colour is read from the real percept). Prints one
line per robot and resolution: pucks found of the 27 not held, wrong-colour finds, blobs
matching no puck, the carried colour, the chosen tolerance.

Then each photo against our render of the same layout (issue 22, "checked against the
real photos"). Per robot and resolution, the robot's own lens is fitted to that photo's
clicked points (``camera_study.fit``, roll held at 0 as the project's camera has none;
``--fit origin``: fit B, the camera at the grid's origin as the code takes it; ``offset``:
fit D, the optical centre dx, dy off it) and set in the config; with the robot's gripper
masks (``with_masks``) this calibration gives our render tables (``build_render_tables``),
and the project's renderer (``render_labels``) draws the 28 pucks (the held one too) at
their floor points relative to the camera, coloured by the checkerboard, on the default
stadium with its rim as far ahead as the photo shows its foot on the meridian. The
photo is segmented with the same calibration, and both label images are measured by one
``Sensor`` (gripper sample blanked for the blobs, as above; the percept's BZ and carried
colour unblanked). A grid puck's photo blob is the one of its colour whose centre is
within 3 px (at 160 x 120, scaled) of the clicked point; its render blob holds the pixel
where the fit images its top's centre. Per puck: found with the right colour, the centre
distance between the two blobs (px, and at 160 x 120), the ground-area ratio photo /
render, and diagnostics: a "tops only" render (pucks 0.05 cm tall, their tops where the
fit puts them) for its area ratio and centre distance, the coloured top's width on the
photo blob's centre row over the tops-only blob's, times 6.3 cm, and the photo blob's area
under the default lens. Summaries per robot and resolution print as lines and as a
Markdown table; ``--pucks`` prints every puck. Figures (``--out``): segment_area.png,
segment_centroid.png (numbers only) and segment_render.png (our render, no photo pixel).
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import camera_study as cs
import numpy as np
from PIL import Image

from patchsort import Config
from patchsort.camera.calibration import Calibration, build_calibration
from patchsort.camera.render import render_labels
from patchsort.camera.render_tables import build_render_tables
from patchsort.camera.segment import (
    UNLABELLED,
    ColourModel,
    fit_colour_model,
    segment,
    srgb_to_lab,
    with_masks,
)
from patchsort.camera.sensor import Sensor, blob_ids
from patchsort.labels import FLOOR, MASKED, PUCK0, WALL
from patchsort.percept import Blob

ROBOTS = ("113", "114", "115", "116")
COLOURS = ("red", "green")
HELD = 24  # line of the held puck, floor (5.08, 0)
N_GRID = 28


def grid_colour(i: int) -> int:
    """Colour code (0 red, 1 green) of grid puck ``i`` (row-major, farthest row first)."""
    return 1 if (i // 7 + i % 7) % 2 == 0 else 0


def load(folder: Path, robot: str, res: str
         ) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """(photo (H, W, 3) uint8, phase1 table (30, 4), (body, hole) masks (H, W) bool; the
    code counts a mask pixel whose blue byte is not 0, GridCalibration.java 101-107)."""
    d = folder / robot if (folder / robot).is_dir() else folder / f"192.168.0.{robot}"
    rgb = np.asarray(Image.open(d / f"grid_{res}.jpg").convert("RGB"))
    table = np.loadtxt(d / f"phase1_{res}.csv", delimiter=",", skiprows=1)
    body, hole = (np.asarray(Image.open(d / f"gripper{n}_{res}.png").convert("RGB"))[..., 2] > 0
                  for n in ("Body", "Hole"))
    return rgb, table, (body, hole)


def example_labels(cal: Calibration, table: np.ndarray, s: float) -> np.ndarray:
    """The example pixels of one photo (module docstring), UNLABELLED elsewhere."""
    h, w = cal.shape
    lab = np.full((h, w), UNLABELLED, dtype=np.uint8)
    rows, cols = np.mgrid[0:h, 0:w]
    g = np.nan_to_num(cal.ground, nan=1e6)
    far = np.ones((h, w), dtype=bool)
    for x, y in table[:N_GRID, 2:4]:
        far &= np.hypot(g[..., 0] - x, g[..., 1] - y) > 5.5
    floor = (cal.has_ground & far & (g[..., 0] >= 3) & (g[..., 0] <= 30)
             & (np.abs(g[..., 1]) <= 33))
    lab[floor] = FLOOR
    lab[int(54 * s):int(56 * s), int(40 * s):int(120 * s)] = WALL
    for i, (xi, yi) in enumerate(table[:N_GRID, :2]):
        if i >= 7:
            lab[np.hypot(rows - yi, cols - xi) <= s] = PUCK0 + grid_colour(i)
    return lab


def score(sensor: Sensor, labels: np.ndarray, table: np.ndarray, s: float
          ) -> tuple[int, int, int, str | None, list[int]]:
    """(found, wrong colour, blobs matching no puck, carried colour, grid lines of the
    pucks not found) of one frame."""
    cal = sensor.calibration
    carried = sensor.percepts(labels[None])[0].carrying
    blank = labels.copy()
    blank.ravel()[cal.gripper_centre] = FLOOR
    blobs = sensor.percepts(blank[None])[0].blobs
    found = wrong = 0
    used = set()
    missed = []
    for i, (xi, yi) in enumerate(table[:N_GRID, :2]):
        if i == HELD:
            continue
        near = [k for k, b in enumerate(blobs) if np.hypot(b.row - yi, b.col - xi) <= 3 * s]
        used.update(near)
        if any(blobs[k].colour == grid_colour(i) for k in near):
            found += 1
        else:
            missed.append(i)
            wrong += bool(near)
    unmatched = sum(1 for k, b in enumerate(blobs)
                    if k not in used and np.hypot(b.row - table[HELD, 1],
                                                  b.col - table[HELD, 0]) > 10 * s)
    return found, wrong, unmatched, None if carried is None else COLOURS[carried], missed


# ---- our render of the same layout (issue 22: "checked against the real photos") -------

#: the own-fit variants (``camera_study.fit`` of each photo's clicked points, roll held at 0:
#: the project's camera has none; freeing it lowers the RMS by at most 0.13 px, 0.27 on
#: robot 114's offset fit): "origin",
#: camera_study's fit B (the camera at the grid's origin, the code's convention, as
#: ``phase1_*.csv`` gives the pucks); "offset", its fit D (the optical centre dx, dy off
#: the origin, the pucks placed relative to it)
FITS = {"origin": ("f", "k1", "row0", "col0", "pitch", "height"),
        "offset": ("f", "k1", "row0", "col0", "pitch", "height", "dx", "dy")}
TOPS_HEIGHT = 0.05  # cm: the "tops only" diagnostic render's puck height
NEAR = 10.0  # cm: ground areas are compared for pucks at least this far from the camera
AREA_TOLERANCE = 0.25
ACROSS_WITHIN = 20.0  # cm: the coloured top's width is read off the blobs this near (wide)


def own_fit(table: np.ndarray, s: float, kind: str) -> tuple[cs.Cam, float]:
    """(lens and mounting, RMS px at 160 x 120) fitted to one photo's clicked points: the
    grid's 28 pucks, the clicks converted to 160 x 120 pixel units as the config's lens
    scales them (pixel centre i at 160 x 120 is (i + 0.5) s - 0.5)."""
    pix = (table[:N_GRID, [1, 0]] + 0.5) / s - 0.5
    floor = table[:N_GRID, 2:4]
    c = cs.fit({"r": (pix, floor)}, FITS[kind]).cams["r"]
    return c, cs.rms_of(c, pix, floor)


def own_config(base: Config, c: cs.Cam, puck_height: float | None = None) -> Config:
    """``base`` with the camera of fit ``c`` (its pucks' tops stay at the fit's 0.6 below
    the lens when ``puck_height`` changes the pucks' height)."""
    ph = base.pucks.height if puck_height is None else puck_height
    return base.with_overrides({
        "camera.focal": c.f, "camera.k1": c.k1, "camera.principal_point": [c.col0, c.row0],
        "camera.pitch_deg": c.pitch, "camera.mount_height": c.height - cs.PUCK_H + ph,
        "pucks.height": ph})


def rim_distance(labels: np.ndarray, cal: Calibration, s: float) -> float:
    """Ground distance (cm) of the foot of the rim on a photo's label image: down each
    column within 10 px (at 160 x 120, scaled) of the meridian, from the first floor ray,
    the first run of WALL (starting within 3 px) and the first pixel below it; the median
    over the columns."""
    mer = int(round(cal.meridian))
    dist = cal.ground_distance
    h = cal.height
    feet = []
    for col in range(mer - int(10 * s), mer + int(10 * s) + 1):
        floor = np.flatnonzero(cal.has_ground[:, col])
        if floor.size == 0:
            continue
        k = start = int(floor[0])
        while k < h and labels[k, col] != WALL and k < start + 3 * s:
            k += 1
        while k < h and labels[k, col] == WALL:
            k += 1
        if k < h and np.isfinite(dist[k, col]):
            feet.append(dist[k, col])
    if not feet:
        raise ValueError("no rim found on the photo near the meridian")
    return float(np.median(feet))


def render_grid(config: Config, cal: Calibration, table: np.ndarray, c: cs.Cam,
                rim: float) -> np.ndarray:
    """Our label image (H, W) of the grid layout: the project's renderer with render tables
    of ``cal`` (the own fit with the robot's masks), the 28 pucks (the held one too) at
    their floor points relative to the camera (less the fit's dx, dy), coloured by the
    checkerboard; the robot stands on the default stadium facing its long straight side
    with the rim ``rim`` cm ahead of the camera, as the photo shows it."""
    tables = build_render_tables(config, cal)
    cam_x = cal.camera_x
    y0 = config.table.width / 2 - rim - cam_x
    heading = math.pi / 2
    local = np.column_stack([cam_x + table[:N_GRID, 2] - c.dx, table[:N_GRID, 3] - c.dy])
    ch, sh = math.cos(heading), math.sin(heading)
    world = np.column_stack([ch * local[:, 0] - sh * local[:, 1],
                             y0 + sh * local[:, 0] + ch * local[:, 1]])
    colours = np.array([grid_colour(i) for i in range(N_GRID)])
    return render_labels(tables, np.array([[0.0, y0, heading]]), np.array([-1]), world,
                         colours, np.zeros((0, 3)))[0]


@dataclass
class Seen:
    """What one label image gives: the percept (carried colour, BZ), the blobs of the
    frame with its gripper sample blanked, each pixel's blob number, and per blob whether
    it touches a MASKED pixel or the image edge (cut by the image circle or a mask)."""

    carried: int | None
    bz: np.ndarray
    blobs: tuple[Blob, ...]
    ids: np.ndarray
    cut: np.ndarray


def see(sensor: Sensor, labels: np.ndarray) -> Seen:
    cal = sensor.calibration
    p = sensor.percepts(labels[None])[0]
    blank = labels.copy()
    blank.ravel()[cal.gripper_centre] = FLOOR
    blobs = sensor.percepts(blank[None])[0].blobs
    ids = blob_ids(blank[None], cal)[0]
    edge = np.pad(blank == MASKED, 1, constant_values=True)
    h, w = blank.shape
    near = np.zeros((h, w), dtype=bool)
    for dr in (0, 1, 2):
        for dc in (0, 1, 2):
            near |= edge[dr:dr + h, dc:dc + w]
    cut = np.zeros(len(blobs) + 1, dtype=bool)
    cut[np.unique(ids[near & (ids > 0)])] = True
    return Seen(p.carrying, np.asarray(p.bz, dtype=float), blobs, ids, cut[1:])


@dataclass
class Puck:
    """One grid puck on a photo and on our render (blob indices into ``Seen.blobs``;
    photo None: not found with the right colour)."""

    line: int
    x: float
    y: float
    colour: int
    photo: int | None
    wrong: bool  # a blob of the other colour lies at its clicked point
    render: int | None
    click: tuple[float, float]  # the clicked pixel (row, col)
    top: tuple[float, float]  # where the fit images its top's centre (row, col)
    shared: bool = False  # its photo blob is also another grid puck's

    @property
    def distance(self) -> float:
        return math.hypot(self.x, self.y)


def match(photo: Seen, render: Seen, table: np.ndarray, cal: Calibration, c: cs.Cam,
          s: float) -> list[Puck]:
    """Each grid puck's blob on the photo (of its colour, centre within 3 px at
    160 x 120, scaled, of the clicked point, the nearest) and on the render (the blob
    holding the pixel where the fit images its top's centre; else the nearest of its
    colour within 3 px of it)."""
    out = []
    for i in range(N_GRID):
        if i == HELD:
            continue
        xi, yi, x, y = table[i]
        col = grid_colour(i)
        near = [(math.hypot(b.row - yi, b.col - xi), k) for k, b in enumerate(photo.blobs)
                if math.hypot(b.row - yi, b.col - xi) <= 3 * s]
        right = sorted(d for d in near if photo.blobs[d[1]].colour == col)
        pr, pc = cal.project(np.array([cal.camera_x + x - c.dx, y - c.dy, cs.PUCK_H]))
        r0, c0 = int(round(float(pr))), int(round(float(pc)))
        k = (int(render.ids[r0, c0]) - 1
             if 0 <= r0 < cal.height and 0 <= c0 < cal.width else -1)
        if k < 0 or render.blobs[k].colour != col:
            cand = sorted((math.hypot(b.row - pr, b.col - pc), j)
                          for j, b in enumerate(render.blobs)
                          if b.colour == col and math.hypot(b.row - pr, b.col - pc) <= 3 * s)
            k = cand[0][1] if cand else -1
        out.append(Puck(i, float(x), float(y), col, right[0][1] if right else None,
                        bool(near) and not right, k if k >= 0 else None,
                        (float(yi), float(xi)), (float(pr), float(pc))))
    used = [p.photo for p in out if p.photo is not None]
    for p in out:
        p.shared = p.photo is not None and used.count(p.photo) > 1
    return out


@dataclass
class Row:
    """One grid puck of one robot and resolution, as reported."""

    res: str
    robot: str
    puck: Puck
    photo_area: float
    render_area: float
    tops_area: float
    default_area: float  # the photo's blob under the default lens (the existing sensor)
    shift: float  # centre distance photo - render, px
    tops_shift: float  # centre distance photo - tops-only render, px
    photo_off: float  # photo blob centre - clicked point, px
    fit_off: float  # clicked point - the fit's image of the top's centre, px
    render_off: float  # render blob centre - the fit's image of the top's centre, px
    across: float  # the photo's coloured top across, cm, by its width on its centre row
    chroma: float  # mean Lab chroma of the photo's pixels within 1 px (scaled) of the click
    delta_e: float  # their mean Delta E from the model's centroid of the puck's colour
    s: float
    photo_cut: bool
    render_cut: bool

    @property
    def found(self) -> bool:
        return self.puck.photo is not None and self.puck.render is not None

    @property
    def ratio(self) -> float:
        return self.photo_area / self.render_area if self.found else math.nan

    @property
    def tops_ratio(self) -> float:
        return self.photo_area / self.tops_area if self.found and self.tops_area else math.nan


def compare(res: str, robot: str, rgb: np.ndarray, table: np.ndarray,
            masks: tuple[np.ndarray, np.ndarray], model: ColourModel, base: Config,
            default_sensor: Sensor, kind: str) -> tuple[list[Row], dict[str, Any]]:
    """Photo against our render of one robot at one resolution (module docstring)."""
    s = base.camera.width / 160
    c, rms = own_fit(table, s, kind)
    config = own_config(base, c)
    cal = with_masks(build_calibration(config), *masks)
    sensor = Sensor(config, calibration=cal)
    photo_labels = segment(rgb, model, cal)
    rim = rim_distance(photo_labels, cal, s)
    render_labels_ = render_grid(config, cal, table, c, rim)
    # the tops-only diagnostic colours the whole top, whatever --colour-diameter renders
    tops_config = own_config(base, c, TOPS_HEIGHT).with_overrides(
        {"pucks.colour_diameter": None})
    tops_cal = with_masks(build_calibration(tops_config), *masks)
    tops_labels = render_grid(tops_config, tops_cal, table, c, rim)
    photo, render, tops = (see(sensor, lab) for lab in (photo_labels, render_labels_,
                                                        tops_labels))
    # the photo's blobs under the default lens (the study's first part), for its areas
    default = see(default_sensor, segment(rgb, model, default_sensor.calibration))
    lab = srgb_to_lab(rgb)
    grid_r, grid_c = np.mgrid[0:cal.height, 0:cal.width]
    rows = []
    for p in match(photo, render, table, cal, c, s):
        centre = lab[np.hypot(grid_r - p.click[0], grid_c - p.click[1]) <= s]
        cents = model.centroids[list(model.codes).index(PUCK0 + p.colour)]
        chroma = float(np.hypot(centre[:, 1], centre[:, 2]).mean())
        delta_e = float(np.linalg.norm(centre - cents, axis=1).mean())
        pb = photo.blobs[p.photo] if p.photo is not None else None
        rb = render.blobs[p.render] if p.render is not None else None
        # the tops-only render's blob at the render blob's centre pixel
        tops_area = tops_shift = across = math.nan
        if rb is not None:
            k = int(tops.ids[int(round(rb.row)), int(round(rb.col))]) - 1
            if k < 0:
                k = int(np.argmin([math.hypot(b.row - rb.row, b.col - rb.col)
                                   for b in tops.blobs]))
            tb = tops.blobs[k]
            tops_area = tb.area
            if pb is not None:
                tops_shift = math.hypot(pb.row - tb.row, pb.col - tb.col)
                # on the photo blob's centre row: its width over the tops-only blob's,
                # times the puck's diameter
                row = int(round(pb.row))
                wide = int(np.sum(tops.ids[row] == k + 1))
                if wide:
                    across = (int(np.sum(photo.ids[row] == p.photo + 1)) / wide
                              * config.pucks.diameter)
        dflt = math.nan
        if pb is not None:
            near = [b for b in default.blobs if b.colour == p.colour
                    and math.hypot(b.row - pb.row, b.col - pb.col) <= 1.0]
            dflt = near[0].area if near else math.nan
        rows.append(Row(
            res, robot, p, pb.area if pb else math.nan, rb.area if rb else math.nan,
            tops_area, dflt,
            math.hypot(pb.row - rb.row, pb.col - rb.col) if pb and rb else math.nan,
            tops_shift,
            math.hypot(pb.row - p.click[0], pb.col - p.click[1]) if pb else math.nan,
            math.hypot(p.click[0] - p.top[0], p.click[1] - p.top[1]),
            math.hypot(rb.row - p.top[0], rb.col - p.top[1]) if rb else math.nan,
            across, chroma, delta_e, s,
            bool(photo.cut[p.photo]) if p.photo is not None else False,
            bool(render.cut[p.render]) if p.render is not None else False))
    extra = {"fit": c, "rms": rms, "rim": rim, "photo": photo, "render": render,
             "tops": tops, "render_labels": render_labels_, "calibration": cal,
             # the figure's picture: our own body model, not the real masks' outline
             # (those are the authors' data, not ours to show)
             "figure_labels": render_grid(config, build_calibration(config), table, c, rim)}
    return rows, extra


def colour_name(code: int | None) -> str:
    return "none" if code is None else COLOURS[code]


def summarise(rows: list[Row], extra: dict[str, Any]) -> dict[str, Any]:
    """One robot and resolution's numbers: found, centre distances, area ratios, BZ,
    carried colour (and the diagnostics: tops-only render, coloured top, default lens)."""
    found = [r for r in rows if r.found]
    far = [r for r in found if r.puck.distance >= NEAR]
    ratio = np.array([r.ratio for r in far])
    s = rows[0].s
    shift = np.array([r.shift for r in found]) / s
    tops = np.array([r.tops_shift for r in found]) / s
    return {
        "found": len(found), "of": len(rows), "wrong": sum(r.puck.wrong for r in rows),
        "shift_median": float(np.median(shift)), "shift_max": float(shift.max()),
        "tops_shift_median": float(np.median(tops)), "tops_shift_max": float(tops.max()),
        **{f"{k}_{f.__name__}": float(f([getattr(r, k) for r in found])) / s
           for k in ("photo_off", "fit_off", "render_off") for f in (np.median, np.max)},
        "ratio_median": float(np.median(ratio)), "ratio_min": float(ratio.min()),
        "ratio_max": float(ratio.max()), "n_far": len(ratio),
        "within": int(np.sum(np.abs(ratio - 1) <= AREA_TOLERANCE)),
        "tops_ratio_median": float(np.nanmedian([r.tops_ratio for r in far])),
        "across_median": float(np.nanmedian([r.across for r in found
                                              if r.puck.distance <= ACROSS_WITHIN])),
        "default_median": float(np.nanmedian([r.default_area / r.photo_area for r in far])),
        "cut_render": sum(r.render_cut for r in found), "cut_photo": sum(r.photo_cut
                                                                          for r in found),
        "shared": sum(r.puck.shared for r in found),
        "bz_photo": extra["photo"].bz, "bz_render": extra["render"].bz,
        "carried_photo": colour_name(extra["photo"].carried),
        "carried_render": colour_name(extra["render"].carried),
        "rms": extra["rms"], "rim": extra["rim"], "s": s}


def summary_line(d: dict[str, Any]) -> str:
    return (f"found {d['found']}/{d['of']} ({100 * d['found'] / d['of']:.0f} %), wrong "
            f"colour {d['wrong']}; centre distance (px at 160x120) median "
            f"{d['shift_median']:.2f} max {d['shift_max']:.2f} (tops only "
            f"{d['tops_shift_median']:.2f} / {d['tops_shift_max']:.2f}; photo blob - click "
            f"{d['photo_off_median']:.2f} / {d['photo_off_max']:.2f}, click - fit "
            f"{d['fit_off_median']:.2f} / {d['fit_off_max']:.2f}, render blob - fit "
            f"{d['render_off_median']:.2f} / {d['render_off_max']:.2f}); area photo/render "
            f"(>= {NEAR:g} cm) median {d['ratio_median']:.2f} range {d['ratio_min']:.2f}-"
            f"{d['ratio_max']:.2f}, within {AREA_TOLERANCE:.0%} {d['within']}/{d['n_far']} "
            f"(photo/tops-only median {d['tops_ratio_median']:.2f}; coloured top "
            f"{d['across_median']:.1f} cm across (<= {ACROSS_WITHIN:g} cm); default lens/own "
            f"{d['default_median']:.2f}); blobs cut render {d['cut_render']} photo "
            f"{d['cut_photo']}, shared {d['shared']}; BZ (red, green) photo "
            f"{d['bz_photo'][0]:.3f}, {d['bz_photo'][1]:.3f} render {d['bz_render'][0]:.3f}, "
            f"{d['bz_render'][1]:.3f}; carried photo {d['carried_photo']} render "
            f"{d['carried_render']}; fit RMS {d['rms']:.2f} px, rim at {d['rim']:.0f} cm")


def markdown_table(table: list[tuple[str, str, dict[str, Any]]]) -> str:
    """The summary as the report's table."""
    lines = ["| resolution | robot | found, right colour | centre distance median / max, "
             "px at 160 x 120 (px) | area photo/render >= 10 cm: median (range) | within "
             "25 % | BZ red, green: photo / render | carried: photo / render |",
             "|---|---|---|---|---|---|---|---|"]
    for res, robot, d in table:
        lines.append(
            f"| {res.replace('x', ' x ')} | {robot} | {d['found']}/{d['of']} "
            f"({100 * d['found'] / d['of']:.0f} %) | {d['shift_median']:.2f} / "
            f"{d['shift_max']:.2f} ({d['shift_median'] * d['s']:.1f} / "
            f"{d['shift_max'] * d['s']:.1f}) | {d['ratio_median']:.2f} ({d['ratio_min']:.2f}-"
            f"{d['ratio_max']:.2f}) | {d['within']}/{d['n_far']} | {d['bz_photo'][0]:.3f}, "
            f"{d['bz_photo'][1]:.3f} / {d['bz_render'][0]:.3f}, {d['bz_render'][1]:.3f} | "
            f"{d['carried_photo']} / {d['carried_render']} |")
    return "\n".join(lines)


def puck_line(r: Row) -> str:
    p = r.puck
    return (f"  puck {p.line:2d} ({p.x:5.2f}, {p.y:+6.2f}) {p.distance:5.1f} cm "
            f"{COLOURS[p.colour]:5s} found {r.found!s:5s} wrong {p.wrong!s:5s} "
            f"area photo {r.photo_area:6.2f} render {r.render_area:6.2f} tops "
            f"{r.tops_area:6.2f} default-lens photo {r.default_area:6.2f} ratio "
            f"{r.ratio:5.2f} (tops {r.tops_ratio:5.2f}) across {r.across:4.1f} cm; centre "
            f"distance {r.shift:5.2f} px (tops {r.tops_shift:5.2f}; photo - click "
            f"{r.photo_off:4.2f}, click - fit {r.fit_off:4.2f}, render - fit "
            f"{r.render_off:4.2f}); centre chroma {r.chroma:4.1f} Delta E {r.delta_e:4.1f}"
            f"{' cut(photo)' if r.photo_cut else ''}{' cut(render)' if r.render_cut else ''}"
            f"{' shared' if p.shared else ''}")


def figures(rows: list[Row], extras: dict[tuple[str, str], dict[str, Any]],
            res_list: list[str], out: Path, other: tuple[str, list[Row]] | None = None
            ) -> list[Path]:
    """segment_area.png, segment_centroid.png (numbers only) and segment_render.png (our
    render of the layout for each robot at the first resolution, with both blob centres:
    no photo pixel is drawn)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from patchsort.draw.palette import colour_view, label_palette

    out.mkdir(parents=True, exist_ok=True)
    marks = dict(zip(ROBOTS, ("o", "s", "^", "D"), strict=True))
    paths = []
    for name, value, ylabel, ref in (
            ("segment_area.png", lambda r: r.ratio,
             "ground area photo / render", (1 - AREA_TOLERANCE, 1, 1 + AREA_TOLERANCE)),
            ("segment_centroid.png", lambda r: r.shift / r.s,
             "centre distance, px at 160 x 120", ())):
        fig, axs = plt.subplots(1, len(res_list), figsize=(4.2 * len(res_list), 3.6),
                                sharey=True, squeeze=False)
        for ax, res in zip(axs[0], res_list, strict=True):
            for robot in ROBOTS:
                rr = [r for r in rows if r.res == res and r.robot == robot and r.found]
                cut = np.array([r.photo_cut or r.render_cut for r in rr], dtype=bool)
                x = np.array([r.puck.distance for r in rr])
                y = np.array([value(r) for r in rr])
                line = ax.plot(x[~cut], y[~cut], marks[robot], ms=4, mfc="none",
                               label=robot)[0]
                ax.plot(x[cut], y[cut], marks[robot], ms=4, color=line.get_color())
            if name == "segment_area.png":
                tops = [r for r in rows if r.res == res and r.found]
                ax.plot([r.puck.distance for r in tops], [r.tops_ratio for r in tops], ".",
                        ms=2, color="0.6", label="vs tops only")
            elif other is not None:
                more = [r for r in other[1] if r.res == res and r.found]
                ax.plot([r.puck.distance for r in more], [r.shift / r.s for r in more], ".",
                        ms=2, color="0.6", label=f"fit {other[0]!r}")
            for v in ref:
                ax.axhline(v, color="0.5", lw=0.7, ls="-" if v == 1 else "--")
            ax.axvline(NEAR, color="0.8", lw=0.7)
            ax.set_title(res, fontsize=9)
            ax.set_xlabel("puck distance from the camera (cm)")
        axs[0, 0].set_ylabel(ylabel)
        axs[0, 0].legend(fontsize=7, title="robot (filled: blob cut)", title_fontsize=7)
        fig.tight_layout()
        fig.savefig(out / name, dpi=90)
        plt.close(fig)
        paths.append(out / name)
    res = res_list[0]
    fig, axs = plt.subplots(2, 2, figsize=(11, 6.2))
    for ax, robot in zip(axs.ravel(), ROBOTS, strict=True):
        extra = extras[(res, robot)]
        cal = extra["calibration"]
        ax.imshow(colour_view(extra["figure_labels"], label_palette(COLOURS)),
                  interpolation="nearest")
        photo, render = extra["photo"], extra["render"]
        for r in (r for r in rows if r.res == res and r.robot == robot):
            if r.puck.render is None:
                continue
            rb = render.blobs[r.puck.render]
            ax.plot(rb.col, rb.row, "+", color="b", ms=7, mew=1.2)
            if r.puck.photo is None:
                ax.plot(rb.col, rb.row, "o", color="m", ms=9, mfc="none")
                continue
            pb = photo.blobs[r.puck.photo]
            ax.plot([pb.col, rb.col], [pb.row, rb.row], "-", color="k", lw=0.8)
            ax.plot(pb.col, pb.row, "x", color="k", ms=6, mew=1.2)
        ax.set_xlim(-0.5, cal.width - 0.5)
        ax.set_ylim(cal.height - 0.5, 0.38 * cal.height)
        ax.set_title(f"robot {robot}", fontsize=9)
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle(f"our render of the grid at {res}, each robot's own fit (our own gripper "
                 "drawn; blobs measured with the real masks)\n+ our blob centre, x the "
                 "photo's, o not found on the photo", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "segment_render.png", dpi=90)
    plt.close(fig)
    paths.append(out / "segment_render.png")
    return paths


def check_data(folder: Path, res_list: list[str]) -> None:
    """Exit with a clear message unless ``folder`` holds every file the study reads."""
    if not folder.is_dir():
        raise SystemExit(f"segment_study: {folder} is not a folder (give the folder of the "
                         f"robots' grid_calib folders, 113..116 or 192.168.0.113..116)")
    missing = []
    for r in ROBOTS:
        d = folder / r if (folder / r).is_dir() else folder / f"192.168.0.{r}"
        if not d.is_dir():
            missing.append(f"{folder / r} (or {d})")
            continue
        for res in res_list:
            for name in (f"grid_{res}.jpg", f"phase1_{res}.csv", f"gripperBody_{res}.png",
                         f"gripperHole_{res}.png"):
                if not (d / name).is_file():
                    missing.append(str(d / name))
    if missing:
        raise SystemExit("segment_study: missing from the data folder:\n  "
                         + "\n  ".join(missing))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("data", type=Path, help="folder of the robots' grid_calib folders")
    ap.add_argument("--res", nargs="+", default=["160x120", "320x240", "640x480"])
    ap.add_argument("--model-out", type=Path, metavar="FILE",
                    help="write the model fitted to all four robots (the first --res) as "
                    "a config for patchsort perceive")
    ap.add_argument("--fit", nargs="+", choices=list(FITS), default=list(FITS),
                    help="own-fit variants to render with (the first one's figures)")
    ap.add_argument("--pucks", action="store_true", help="print every grid puck's numbers")
    ap.add_argument("--out", type=Path, default=Path("docs/fidelity"),
                    help="folder for the figures")
    ap.add_argument("--no-figures", action="store_true")
    ap.add_argument("--colour-diameter", type=float, metavar="CM",
                    help="render the pucks coloured only on a disc this wide on their top "
                    "(pucks.colour_diameter; the real pucks' 4.6 cm); default: the whole "
                    "puck, as a trial renders")
    args = ap.parse_args()
    for res in args.res:
        if not res.count("x") == 1 or not all(v.isdigit() for v in res.split("x")):
            raise SystemExit(f"segment_study: --res {res!r}: give W x H as 160x120")
    check_data(args.data, args.res)
    rows: dict[str, list[Row]] = {k: [] for k in args.fit}
    extras: dict[str, dict[tuple[str, str], dict[str, Any]]] = {k: {} for k in args.fit}
    for res in args.res:
        w, h = (int(v) for v in res.split("x"))
        config = Config.paper().with_overrides({"camera.width": w, "camera.height": h,
                                                "pucks.colours": list(COLOURS),
                                                "pucks.colour_diameter": args.colour_diameter})
        s = w / 160
        data = {r: load(args.data, r, res) for r in ROBOTS}
        cals = {r: with_masks(Sensor(config).calibration, *m) for r, (_, _, m) in data.items()}
        examples = {r: (rgb, example_labels(cals[r], t, s)) for r, (rgb, t, _) in data.items()}
        for r in ROBOTS:
            sensor = Sensor(config, calibration=cals[r])
            cal = sensor.calibration
            model: ColourModel
            model, report = fit_colour_model([examples[o] for o in ROBOTS if o != r])
            labels = segment(data[r][0], model, cal)
            found, wrong, extra, carried, missed = score(sensor, labels, data[r][1], s)
            print(f"{res} robot {r}: found {found}/27 ({100 * found / 27:.0f} %), "
                  f"wrong colour {wrong}, missed {missed}, blobs matching no puck {extra}, "
                  f"carried {carried} (held: green); tolerance {model.tolerance:.1f} "
                  f"(knee {report.knee:g}), example pixels {report.pixels.tolist()}, "
                  f"spread95 {np.round(report.spread, 1).tolist()}")
            for kind in args.fit:
                got, more = compare(res, r, *data[r], model, config, sensor, kind)
                rows[kind] += got
                extras[kind][(res, r)] = more
        if args.model_out is not None and res == args.res[0]:
            model, _ = fit_colour_model(list(examples.values()))
            config.camera.colour_model = model.to_config(COLOURS)
            config.save(args.model_out)
            print(f"model of the four robots -> {args.model_out}")
    for kind in args.fit:
        look = ("whole pucks coloured" if args.colour_diameter is None
                else f"a {args.colour_diameter:g} cm disc of each top coloured")
        print(f"\n== photo against our render, own fit {kind!r}, {look} ==")
        table = []
        for res in args.res:
            for r in ROBOTS:
                got = [row for row in rows[kind] if row.res == res and row.robot == r]
                d = summarise(got, extras[kind][(res, r)])
                table.append((res, r, d))
                print(f"{res} robot {r}: {summary_line(d)}")
                if args.pucks:
                    print("\n".join(puck_line(row) for row in got))
        print(markdown_table(table))
        print("photo colour at the clicked centres, by where the puck lies (mean chroma, "
              "Delta E from its colour's centroid; photo/tops-only area ratio, median):")
        for res in args.res:
            parts = []
            for name, lo, hi in (("|Y| <= 10", 0, 11), ("|Y| 20", 11, 25),
                                 ("|Y| 30", 25, 40)):
                got = [row for row in rows[kind] if row.res == res and row.found
                       and lo <= abs(row.puck.y) < hi]
                parts.append(f"{name}: {np.mean([g.chroma for g in got]):.1f}, "
                             f"{np.mean([g.delta_e for g in got]):.1f}; "
                             f"{np.median([g.tops_ratio for g in got]):.2f}")
            print(f"  {res}: " + " | ".join(parts))
    if not args.no_figures:
        kind = args.fit[0]
        other = (args.fit[1], rows[args.fit[1]]) if len(args.fit) > 1 else None
        for path in figures(rows[kind], extras[kind], args.res, args.out, other):
            print(f"figure -> {path}")


if __name__ == "__main__":
    main()
