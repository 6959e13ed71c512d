"""``patchsort snapshot``: what every robot sees at one step, as pictures and data.

Runs a trial to ``--step`` and writes ``world.png`` (top view, robots numbered) and, per
robot i, ``camera_<i>.png`` (the photo-like view with BZ, avoidance zones and blobs, as in
the paper's figures 1, 3 and 4), ``camera_<i>.npy`` (the label image), ``view_<i>.png``
(the plain colour view, one pixel per camera pixel: a picture ``patchsort perceive`` and
``fit-colours`` read back exactly by default), ``photo_<i>.png`` (the photo-like view, one
pixel per camera pixel: the cream table, the pucks' white sides, the own blue gripper),
``photo_<i>.npy`` (the labels a photo's colours give back: the label image with the
pucks' side pixels 255, not labelled, as ``fit-colours`` takes example labels) and
``percept_<i>.json``.
"""

from __future__ import annotations

import argparse
import io
from pathlib import Path

import numpy as np
from PIL import Image

from patchsort.commands.common import add_config_flags, config_from_args
from patchsort.config import ConfigError
from patchsort.labels import FLOOR, MASKED, PUCK0, PUCK_SIDE, ROBOT, WALL
from patchsort.outputs import atomic_write, json_text, prepare_out_dir
from patchsort.simulation import Simulation

HELP = "run a trial to a step and write each robot's camera view, labels and percept"


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_config_flags(p, steps=False)
    p.add_argument("--step", type=int, default=500, metavar="N",
                   help="control step to stop at (default 500)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created)")
    p.add_argument("--force", action="store_true", help="write into a non-empty folder")
    p.add_argument("--magnify", type=int, default=4, metavar="K",
                   help="pixel size of camera_<i>.png (default 4)")


def _png(rgb: np.ndarray) -> bytes:
    buf = io.BytesIO()
    Image.fromarray(rgb).save(buf, format="PNG")
    return buf.getvalue()


def _npy(a: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, a, allow_pickle=False)
    return buf.getvalue()


def run(args: argparse.Namespace) -> int:
    from patchsort.camera.look import robot_poses, surfaces
    from patchsort.camera.segment import UNLABELLED
    from patchsort.camera.sensor import blob_ids, percept_dict
    from patchsort.draw.camera import draw_camera
    from patchsort.draw.palette import colour_view, label_palette, photo_palette
    from patchsort.draw.world import draw_world

    if args.step < 0:
        raise ConfigError(f"--step: must be >= 0 (got {args.step})")
    if args.magnify < 1 or args.magnify > 16:
        raise ConfigError(f"--magnify: must be 1..16 (got {args.magnify})")
    config = config_from_args(args)
    sim = Simulation(config)
    sensor = sim.sensor  # builds the calibration: bad camera input fails before running
    out = Path(args.out)
    prepare_out_dir(out, args.force)
    atomic_write(out / "config.toml", config.to_toml())
    sim.step(args.step)
    state = sim.state()
    percepts = sim.percepts()
    labels = sensor.labels
    robots = list(range(len(percepts)))
    camera = sensor.camera
    surface = surfaces(camera.render_tables, camera.masked_surfaces, labels,
                       robot_poses(state, robots), state.puck_xy, state.puck_colour)
    photos = np.take(photo_palette(state.colours), surface, axis=0)
    ids = blob_ids(labels, sensor.calibration)
    behaviours = sim.behaviours()
    atomic_write(out / "world.png", _png(draw_world(state, config, behaviours=behaviours)))
    colours = state.colours
    palette = label_palette(colours)
    legend = {"FLOOR": FLOOR, "WALL": WALL, "ROBOT": ROBOT, "MASKED": MASKED,
              **{f"PUCK_{c}": PUCK0 + k for k, c in enumerate(colours)}}
    for i, p in enumerate(percepts):
        atomic_write(out / f"camera_{i}.png",
                     _png(draw_camera(labels[i], sensor.calibration, p, magnify=args.magnify,
                                      ids=ids[i], rgb=photos[i])))
        atomic_write(out / f"camera_{i}.npy", _npy(labels[i]))
        atomic_write(out / f"view_{i}.png", _png(colour_view(labels[i], palette)))
        atomic_write(out / f"photo_{i}.png", _png(photos[i]))
        atomic_write(out / f"photo_{i}.npy",
                     _npy(np.where(surface[i] == PUCK_SIDE, UNLABELLED, labels[i])
                          .astype(np.uint8)))
        data = {"robot": i, "step": state.step, "behaviour": behaviours[i],
                "pose": {"x": float(state.robot_xy[i, 0]), "y": float(state.robot_xy[i, 1]),
                         "heading": float(state.robot_heading[i])},
                "labels": legend, **percept_dict(p, colours)}
        atomic_write(out / f"percept_{i}.json", json_text(data))
    print(f"step {state.step}: {len(percepts)} robots -> {out}")
    return 0
