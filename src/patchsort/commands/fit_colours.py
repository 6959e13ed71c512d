"""``patchsort fit-colours``: fit the colour model of photos to examples with known labels.

Each ``--example IMAGE LABELS`` pairs a picture with its labels: a ``.npy`` label image of
our codes (as ``patchsort snapshot`` writes them; 255 = not labelled) or a PNG painted in
the colours of our camera view (``draw.palette.label_palette``: floor white, wall black,
robot blue, the pucks in their colours; any other colour = not labelled). The fit
(``camera.segment.fit_colour_model``) gives one Lab centroid per labelled class and a
tolerance chosen by measurement on the examples; the result is a ``[camera.colour_model]``
TOML fragment for the config (stdout, or ``--out``), with the figures the tolerance was
chosen by on stderr.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import tomli_w

from patchsort.commands.common import load_config
from patchsort.commands.perceive import read_rgb
from patchsort.config import Config, ConfigError
from patchsort.outputs import OutputError, atomic_write

HELP = "fit the colour model of photos ([camera.colour_model]) to labelled examples"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--example", nargs=2, action="append", required=True,
                   metavar=("IMAGE", "LABELS"),
                   help="a picture and its labels (.npy codes, or a PNG in the camera "
                   "view's colours); repeatable")
    p.add_argument("--config", metavar="FILE", help="TOML config (its pucks.colours name "
                   "the puck classes; default: the paper's)")
    p.add_argument("--fallback", choices=("floor", "wall", "masked"), default="floor",
                   help="class of pixels near no centroid (default floor)")
    p.add_argument("--out", metavar="FILE", help="write the TOML fragment here (default: stdout)")
    p.add_argument("--force", action="store_true", help="overwrite --out")


def read_labels(path: Path, shape: tuple[int, int], colours: tuple[str, ...]) -> np.ndarray:
    """(H, W) uint8 label codes of a ``.npy`` or palette-coloured PNG (255 = unlabelled)."""
    from patchsort.camera.segment import UNLABELLED
    from patchsort.draw.palette import label_palette
    from patchsort.labels import FLOOR, MASKED, PUCK0, ROBOT, WALL

    if not path.is_file():
        raise ConfigError(f"LABELS: no such file: {path}")
    if path.suffix.lower() == ".npy":
        try:
            labels = np.load(path, allow_pickle=False)
        except (ValueError, OSError) as err:
            raise ConfigError(f"LABELS: {path}: not a .npy array ({err})") from None
        if labels.dtype != np.uint8 or labels.ndim != 2:
            raise ConfigError(f"LABELS: {path}: must be a 2-D uint8 label image, got "
                              f"{labels.ndim}-D {labels.dtype}")
    else:
        rgb = read_rgb(path, "LABELS")
        pal = label_palette(colours)
        labels = np.full(rgb.shape[:2], UNLABELLED, dtype=np.uint8)
        for code in (FLOOR, WALL, ROBOT, MASKED, *(PUCK0 + k for k in range(len(colours)))):
            labels[(rgb == pal[code]).all(axis=-1)] = code
    if labels.shape != shape:
        raise ConfigError(f"LABELS: {path} is {labels.shape[1]} x {labels.shape[0]}, its "
                          f"IMAGE {shape[1]} x {shape[0]}")
    return labels


def run(args: argparse.Namespace) -> int:
    from patchsort.camera.segment import fallback_code, fit_colour_model

    config = load_config(args.config) if args.config else Config.paper()
    colours = tuple(config.pucks.colours)
    out = Path(args.out) if args.out else None
    if out is not None and out.exists() and not args.force:
        raise OutputError(f"--out: {out} exists; pass --force to overwrite it")
    examples = []
    for image, labels in args.example:
        rgb = read_rgb(Path(image), "IMAGE")
        examples.append((rgb, read_labels(Path(labels), rgb.shape[:2], colours)))
    try:
        model, report = fit_colour_model(examples, fallback_code(args.fallback))
    except ValueError as err:
        raise ConfigError(f"--example: {err}") from None
    section = model.to_config(colours)
    text = tomli_w.dumps({"camera": {"colour_model": section.model_dump(mode="json")}})
    names = list(section.centroids)
    for name, n, spread in zip(names, report.pixels, report.spread, strict=True):
        print(f"{name}: {n} pixels, 95 % within Delta E {spread:.1f}", file=sys.stderr)
    print(f"tolerance {model.tolerance:.1f} (knee {report.knee:g}; balanced accuracy "
          f"{report.scores.max():.3f})", file=sys.stderr)
    if out is None:
        sys.stdout.write(text)
    else:
        atomic_write(out, text)
        print(f"-> {out}", file=sys.stderr)
    return 0
