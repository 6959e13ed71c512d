"""``patchsort perceive IMAGE...``: the robot's perception of photos (issue 22, part 4).

Each picture is segmented into our label image (``camera.segment``, with the config's
``[camera.colour_model]``; without one, the colours of our own renders' colour view, so
a picture of a render reads back as its labels), measured by the very sensor a trial
uses (``Sensor.percepts``) and shown to a controller. Per picture, ``DIR/<name>.json``
holds the percept (``percept_dict``), the behaviour the controller (SEEKER unless
``--controller``) would choose and the blob colour-seek would pick (``target``: its index
in ``blobs``); ``DIR/<name>.png`` shows them (``draw.perception``).

The controller is built fresh for every picture, from ``--seed``'s robot generator, and
asked once: its state is the initial one (no cycle under way, no last target), so the
behaviour is what a robot that has just started would do on this frame.

Every input is checked before anything is written: a missing or unreadable picture, one
of another size than the camera, a mask of another size, two pictures of one name, an
output that exists without ``--force``: one line naming it, exit status 2.
"""

from __future__ import annotations

import argparse
import io
import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from patchsort.commands.common import load_config, with_sets
from patchsort.config import MAX_CAMERA_PIXELS, Config, ConfigError, parse_sets
from patchsort.outputs import OutputError, atomic_write, json_text

if TYPE_CHECKING:
    from patchsort.camera.calibration import Calibration
    from patchsort.camera.segment import ColourModel
    from patchsort.camera.sensor import Sensor
    from patchsort.control.base import Controller
    from patchsort.percept import Blob, Percept

HELP = ("segment photos into label images and write each one's percept, the behaviour "
        "SEEKER would choose and an annotated picture")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("images", nargs="+", metavar="IMAGE", help="pictures (PNG, JPEG, ...)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created)")
    p.add_argument("--force", action="store_true", help="overwrite existing outputs")
    p.add_argument("--config", metavar="FILE",
                   help="TOML config: camera, [camera.colour_model], controller parameters")
    p.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                   help="override any config field (repeatable)")
    p.add_argument("--calibration", metavar="FILE",
                   help="an OCamCalib calib_results.txt of your camera (sets camera.model, and "
                   "the camera's size to the file's unless the config or --set gives one)")
    p.add_argument("--body-mask", metavar="PNG",
                   help="mask of the own gripper body (non-zero blue = body), as the "
                   "authors' gripperBody images")
    p.add_argument("--hole-mask", metavar="PNG",
                   help="mask of the gripper hole a held puck covers (the carried-colour "
                   "sample), as the authors' gripperHole images")
    p.add_argument("--controller", default="seeker", metavar="NAME",
                   help="controller asked for its behaviour (default seeker)")
    p.add_argument("--seed", type=int, default=0, help="the controller's seed (default 0)")
    p.add_argument("--magnify", type=int, default=0, metavar="K",
                   help="pixel size of the pictures (default: 640 px wide panels)")


def camera_config(args: argparse.Namespace) -> Config:
    """The config of ``--config`` / ``--set`` with ``--calibration``, ``--controller`` and
    ``--seed`` applied, each checked (shared with ``patchsort drive``)."""
    config = load_config(args.config) if args.config else Config.paper()
    overrides = parse_sets(args.set)
    if args.calibration:
        if not Path(args.calibration).is_file():
            raise ConfigError(f"--calibration: no such file: {args.calibration}")
        overrides.update({"camera.model": "ocamcalib",
                          "camera.ocamcalib_file": str(args.calibration)})
        given = {"width", "height"} & config.camera.model_fields_set
        if not {"camera.width", "camera.height"} & overrides.keys() and not given:
            overrides.update(_file_size(Path(args.calibration), config))
    if args.seed < 0:
        raise ConfigError(f"--seed: must be >= 0 (got {args.seed})")
    overrides.update({"controller.name": args.controller, "experiment.seed": args.seed})
    return with_sets(config, overrides)


def _file_size(path: Path, config: Config) -> dict[str, object]:
    """The image size a lens file was calibrated at: the camera's size when neither the
    config nor ``--set`` gives one (any aspect: the zones are on the floor)."""
    from patchsort.camera.lens import read_ocamcalib

    lens = read_ocamcalib(path, math.radians(config.camera.fov_deg))
    if lens.width * lens.height > MAX_CAMERA_PIXELS or max(lens.width, lens.height) > 4096:
        raise ConfigError(f"--calibration: {path} is calibrated at {lens.width} x "
                          f"{lens.height}; the camera allows at most 4096 a side and "
                          f"{MAX_CAMERA_PIXELS:,} pixels: set camera.width and camera.height "
                          "to a fraction of it (the lens scales)")
    return {"camera.width": lens.width, "camera.height": lens.height}


def camera_and_colours(args: argparse.Namespace, config: Config
                       ) -> tuple[Calibration, ColourModel]:
    """The camera's calibration with ``--body-mask`` / ``--hole-mask`` in place of our own
    body's, and the colour model photos are read with (the config's, else our renders'
    colour view); shared with ``patchsort drive``."""
    from patchsort.camera.cache import camera_for
    from patchsort.camera.segment import ColourModel, with_masks
    from patchsort.draw.palette import palette_colour_model

    cal = camera_for(config).calibration  # a bad lens or calibration file fails here
    cal = with_masks(cal, read_mask(args.body_mask, cal.shape, "--body-mask"),
                     read_mask(args.hole_mask, cal.shape, "--hole-mask"))
    colours = tuple(config.pucks.colours)
    section = config.camera.colour_model
    model = (palette_colour_model(colours) if section is None
             else ColourModel.from_config(section, colours))
    return cal, model


def read_rgb(path: Path, flag: str) -> np.ndarray:
    """(H, W, 3) uint8 of a picture; a missing or unreadable one is one line naming ``flag``."""
    from PIL import Image, UnidentifiedImageError

    if not path.is_file():
        raise ConfigError(f"{flag}: no such file: {path}")
    try:
        with Image.open(path) as im:
            return np.asarray(im.convert("RGB"))
    except (UnidentifiedImageError, OSError, ValueError) as err:
        raise ConfigError(f"{flag}: {path}: not a picture ({type(err).__name__})") from None


def read_mask(path: str | None, shape: tuple[int, int], flag: str) -> np.ndarray | None:
    """A gripper mask PNG of the camera's ``shape`` as (H, W) bool, or None without one."""
    if path is None:
        return None
    rgb = read_rgb(Path(path), flag)
    if rgb.shape[:2] != shape:
        raise ConfigError(f"{flag}: {path} is {rgb.shape[1]} x {rgb.shape[0]}, the camera "
                          f"{shape[1]} x {shape[0]}")
    return rgb[..., 2] > 0  # GridCalibration.java reads a mask pixel by its blue byte


def _pictures(images: list[str], shape: tuple[int, int]) -> list[tuple[Path, np.ndarray]]:
    """The pictures, read and checked: each of the camera's size, no two of one name."""
    pictures: list[tuple[Path, np.ndarray]] = []
    names: dict[str, Path] = {}
    for name in images:
        path = Path(name)
        rgb = read_rgb(path, "IMAGE")
        if rgb.shape[:2] != shape:
            raise ConfigError(f"IMAGE: {path} is {rgb.shape[1]} x {rgb.shape[0]}, the camera "
                              f"{shape[1]} x {shape[0]} (set camera.width and "
                              "camera.height, or give a --calibration of that size)")
        if path.stem in names:
            raise ConfigError(f"IMAGE: {path} and {names[path.stem]} would write the same "
                              f"outputs ({path.stem}.json)")
        names[path.stem] = path
        pictures.append((path, rgb))
    return pictures


def _check_out(out: Path, pictures: list[tuple[Path, np.ndarray]], force: bool) -> None:
    """``--out`` must be a folder (or not yet exist) holding none of the outputs, unless
    ``force``."""
    if out.exists() and not out.is_dir():
        raise OutputError(f"--out: {out} exists and is not a folder")
    for path, _ in pictures:
        for ext in (".json", ".png"):
            written = out / f"{path.stem}{ext}"
            if written.exists() and not force:
                raise OutputError(f"--out: {written} exists; pass --force to overwrite it")


def run(args: argparse.Namespace) -> int:
    from patchsort.camera.sensor import Sensor
    from patchsort.control.base import wants_local_map

    config = camera_config(args)
    if not 0 <= args.magnify <= 16:
        raise ConfigError(f"--magnify: must be 1..16, or 0 for the default (got {args.magnify})")
    cal, model = camera_and_colours(args, config)
    pictures = _pictures(args.images, cal.shape)
    out = Path(args.out)
    _check_out(out, pictures, args.force)
    # the code's later controllers steer on a local map: build it for them
    sensor = Sensor(config, local_map=wants_local_map(fresh_controller(config)),
                    calibration=cal)
    magnify = args.magnify or max(1, 640 // cal.width)
    # everything is made before anything is written
    results = [(path, *_perceive(config, sensor, model, rgb, magnify,
                                 {"image": str(path), "width": cal.width,
                                  "height": cal.height,
                                  "colour_model": ("palette" if config.camera.colour_model is None
                                                   else "config")}))
               for path, rgb in pictures]
    for path, data, png in results:
        atomic_write(out / f"{path.stem}.json", json_text(data))
        atomic_write(out / f"{path.stem}.png", png)
        print(f"{path}: {data['n_blobs']} blobs, carrying {data['carrying'] or 'nothing'}, "
              f"{data['controller']} would choose {data['behaviour']} -> "
              f"{out / path.stem}.json, .png")
    return 0


def _perceive(config: Config, sensor: Sensor, model: ColourModel, rgb: np.ndarray,
              magnify: int, head: dict[str, object]) -> tuple[dict[str, object], bytes]:
    """(the JSON data, the PNG bytes) of one picture."""
    from PIL import Image

    from patchsort.camera.segment import segment
    from patchsort.camera.sensor import blob_ids, percept_dict
    from patchsort.draw.perception import draw_perception
    from patchsort.labels import FLOOR, MASKED, PUCK0, ROBOT, WALL

    cal, colours = sensor.calibration, tuple(config.pucks.colours)
    labels = segment(rgb, model, cal)
    percept = sensor.percepts(labels[None])[0]
    behaviour, target = decide(config, percept)
    legend = {"FLOOR": FLOOR, "WALL": WALL, "ROBOT": ROBOT, "MASKED": MASKED,
              **{f"PUCK_{c}": PUCK0 + k for k, c in enumerate(colours)}}
    data = {**head, "controller": config.controller.name, "seed": config.experiment.seed,
            "behaviour": behaviour,
            "target": next((k for k, b in enumerate(percept.blobs) if b is target), None),
            "n_blobs": len(percept.blobs), "labels": legend,
            **percept_dict(percept, colours)}
    picture = draw_perception(rgb, labels, cal, percept, blob_ids(labels[None], cal)[0],
                              behaviour=behaviour, target=target, magnify=magnify)
    buf = io.BytesIO()
    Image.fromarray(picture).save(buf, format="PNG")
    return data, buf.getvalue()


def fresh_controller(config: Config) -> Controller:
    """A new controller of ``config`` with the generator robot 0 of a trial of
    ``config.experiment.seed`` would have, and the camera's facts: the initial state."""
    from patchsort.control.registry import make_controller
    from patchsort.simulation import controller_facts, trial_generators

    rng = trial_generators(config.experiment.seed, 1)[2][0]
    return make_controller(config, rng, controller_facts(config))


def decide(config: Config, percept: Percept) -> tuple[str, Blob | None]:
    """(behaviour, colour-seek's target) of a fresh controller of ``config`` on one percept.

    The controller (``fresh_controller``) acts once: its state is the initial one, and the
    behaviour is what robot 0 of a trial of that seed would choose on its first frame. The
    target is asked of another fresh controller's colour-seek layer, so it is the blob
    colour-seek would pick whichever behaviour wins the arbitration (None without a
    colour-seek layer or a candidate blob).
    """
    from patchsort.control.arbiter import Subsumption
    from patchsort.control.behaviours import ColourSeek

    ctl = fresh_controller(config)
    ctl.act(percept)
    other = fresh_controller(config)
    target = None
    if isinstance(other, Subsumption):
        seek = next((b for b in other.layers if isinstance(b, ColourSeek)), None)
        target = None if seek is None else seek.choose(percept)
    return ctl.behaviour, target
