"""Segmentation study: colour segmentation of the SRV-1 grid photos against the known grid
(issue 22, part 2).

The real data are not part of this repository (the authors' repository carries no
licence). Point the script at the folder holding one sub-directory per robot (113..116)
with the authors' ``grid_<W>x<H>.jpg``, ``phase1_<W>x<H>.csv`` and
``gripperBody_<W>x<H>.png`` / ``gripperHole_<W>x<H>.png``
(BOTSlab/PuckSwarm ``data/srv1/grid_calib/192.168.0.11{3,4,5,6}``):

    python studies/segment_study.py /path/to/srv1_grid_calib [--res 160x120 320x240 640x480]
        [--model-out photos.toml]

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
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from PIL import Image

from patchsort import Config
from patchsort.camera.calibration import Calibration
from patchsort.camera.segment import (
    UNLABELLED,
    ColourModel,
    fit_colour_model,
    segment,
    with_masks,
)
from patchsort.camera.sensor import Sensor
from patchsort.labels import FLOOR, PUCK0, WALL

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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("data", type=Path, help="folder of the robots' grid_calib folders")
    ap.add_argument("--res", nargs="+", default=["160x120", "320x240", "640x480"])
    ap.add_argument("--model-out", type=Path, metavar="FILE",
                    help="write the model fitted to all four robots (the first --res) as "
                    "a config for patchsort perceive")
    args = ap.parse_args()
    for res in args.res:
        w, h = (int(v) for v in res.split("x"))
        config = Config.paper().with_overrides({"camera.width": w, "camera.height": h,
                                                "pucks.colours": list(COLOURS)})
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
        if args.model_out is not None and res == args.res[0]:
            model, _ = fit_colour_model(list(examples.values()))
            config.camera.colour_model = model.to_config(COLOURS)
            config.save(args.model_out)
            print(f"model of the four robots -> {args.model_out}")


if __name__ == "__main__":
    main()
