"""What an agent observes: its camera image, its label image, its percept as a vector.

Three modes, or a ``Dict`` of several (``obs=("rgb", "percept")`` or ``"rgb+percept"``):

- ``"rgb"``: the camera image, (H, W, 3) uint8, as the viewer's camera panel shows it:
  the photo-like view (``draw.camera.photo_view``: the cream table and its black rim, the
  pucks' coloured tops over white sides, other robots blue, the own gripper's blue body,
  the room grey, black outside the image circle);
- ``"labels"``: the label image, (H, W) uint8, codes 0 FLOOR, 1 WALL, 2 ROBOT, 3 MASKED,
  4 + k puck colour k (``patchsort.labels``);
- ``"percept"``: the ``Percept`` the behaviours read, as a float32 vector whose slots
  ``percept_slots`` names (below).

The percept vector, for colours c_1..c_C and ``n_blobs`` = k:

===============================  ==========================================  ============
slots                            meaning                                     bounds
===============================  ==========================================  ============
``bz_<c>`` x C                   p_i, backup-zone pixels of colour c          [0, 1]
``wall_left``, ``wall_right``    WALL pixels in each half of the wall zone    [0, pixels]
``robot_left``, ``robot_right``  ROBOT pixels in each half of the robot zone  [0, pixels]
``robot_fraction``               p_r, ROBOT pixels over active pixels         [0, 1]
``carrying_<c>`` x C             one-hot carried colour (all 0: unladen)      {0, 1}
``blob<j>_<c>`` x C              one-hot colour of the j-th largest blob      {0, 1}
``blob<j>_bearing``              its centre's bearing, rad, + = left          [-pi, pi]
``blob<j>_range``                its centre's distance from the camera, cm    [0, r_max]
``blob<j>_area``                 its ground area, cm^2 (the paper's size)     [0, a_max]
===============================  ==========================================  ============

The blobs are the k largest by ground area (ties keep the vision's order); missing ones are
all zeros. "pixels" is the number of pixels of that zone half; r_max the farthest ground
point a pixel showing a puck can have (``farthest_puck_point``: the table's length, made
longer by the puck's height along the ray; 191 cm on the paper's table) and a_max the
ground area of all pixels imaging the floor within r_max (a blob is a set of such pixels):
bounds the values can never pass, read from the camera's calibration and the table. A
blob whose pixels image no floor (no ground point, bearing and range NaN in the
``Percept``) gets bearing 0 and range r_max: straight ahead, as far as the camera sees.

The vector is a summary for learners: float32, and only k blobs. What the behaviours read
exactly is the ``Percept`` itself, which every step also hands over in
``info["percept"]`` (``ControllerPolicy`` reads that one).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from gymnasium import spaces

from patchsort.camera.calibration import Calibration
from patchsort.camera.render_tables import RenderTables
from patchsort.config import Config
from patchsort.labels import PUCK0
from patchsort.percept import Percept
from patchsort.world.state import WorldState

MODES = ("rgb", "labels", "percept")


def parse_obs(obs: str | Sequence[str]) -> tuple[str, ...]:
    """The observation modes asked for: one name, a ``+``-joined string or a sequence."""
    names = tuple(obs.split("+")) if isinstance(obs, str) else tuple(obs)
    bad = [n for n in names if n not in MODES]
    if not names or bad or len(set(names)) != len(names):
        raise ValueError(f"obs: {obs!r} is not an observation mode (choose one or more of "
                         f"{', '.join(MODES)}, e.g. 'rgb+percept')")
    return names


def percept_slots(colours: Sequence[str], n_blobs: int) -> list[str]:
    """The name of every slot of the percept vector, in order."""
    slots = [f"bz_{c}" for c in colours]
    slots += ["wall_left", "wall_right", "robot_left", "robot_right", "robot_fraction"]
    slots += [f"carrying_{c}" for c in colours]
    for j in range(n_blobs):
        slots += [f"blob{j}_{c}" for c in colours]
        slots += [f"blob{j}_bearing", f"blob{j}_range", f"blob{j}_area"]
    return slots


class PerceptVector:
    """Writes percepts into the fixed-length vector of ``percept_slots``.

    Args:
        calibration: the camera's tables (colours, zone sizes, ground ranges and areas).
        n_blobs: k, the number of blobs kept (the largest).
        config: for the table and puck sizes that bound a blob's range.
    """

    def __init__(self, calibration: Calibration, n_blobs: int, config: Config) -> None:
        if n_blobs < 0:
            raise ValueError(f"n_blobs: {n_blobs} must be 0 or more")
        cal = calibration
        self.colours = tuple(cal.colours)
        self.n_blobs = n_blobs
        self.slots = percept_slots(self.colours, n_blobs)
        c = len(self.colours)
        dist = cal.ground_distance
        self.r_max = min(float(np.max(dist[cal.has_ground], initial=0.0)),
                         farthest_puck_point(config))
        self.a_max = float(np.sum(cal.ground_area[dist <= self.r_max]))
        zone = [len(cal.wall_left), len(cal.wall_right), len(cal.robot_left),
                len(cal.robot_right)]
        blob_low = [0.0] * c + [-math.pi, 0.0, 0.0]
        blob_high = [1.0] * c + [math.pi, self.r_max, self.a_max]
        low = [0.0] * c + [0.0] * 4 + [0.0] + [0.0] * c + blob_low * n_blobs
        high = [1.0] * c + zone + [1.0] + [1.0] * c + blob_high * n_blobs
        self.space = spaces.Box(np.array(low, dtype=np.float32),
                                np.array(high, dtype=np.float32), dtype=np.float32)

    def unit(self, v: np.ndarray) -> np.ndarray:
        """``v`` scaled to [0, 1] by the space's bounds, float32: what a learner observes
        (blob areas reach 5e4 cm^2; unscaled, they saturate a policy's tanh units). The same
        arithmetic as SuperSuit's ``normalize_obs_v0``, which examples/train_ppo.py trains
        through, so a policy trained there reads this (tests/env/test_env_sb3policy.py)."""
        low, high = self.space.low, self.space.high
        return (v - low) / (high - low) * 1.0 + 0.0

    def __call__(self, p: Percept) -> np.ndarray:
        """The vector of one percept."""
        c = len(self.colours)
        v = np.zeros(len(self.slots), dtype=np.float32)
        v[:c] = p.bz
        v[c:c + 5] = (p.wall_left, p.wall_right, p.robot_left, p.robot_right, p.robot_fraction)
        if p.carrying is not None:
            v[c + 5 + p.carrying] = 1.0
        at = 2 * c + 5
        largest = sorted(p.blobs, key=lambda b: -b.area)[:self.n_blobs]  # stable on ties
        for b in largest:
            v[at + b.colour] = 1.0
            found = math.isfinite(b.bearing) and math.isfinite(b.distance)
            v[at + c:at + c + 3] = ((b.bearing, b.distance) if found else (0.0, self.r_max)) \
                + (b.area,)
            at += c + 3
        return v


def farthest_puck_point(config: Config) -> float:
    """The farthest ground point a pixel showing a puck can have, cm.

    Two points of the stadium are at most ``table.length`` apart, and a ray that meets a
    puck's top (``pucks.height`` above the floor) at distance d meets the floor at
    d * h / (h - height), h the camera's height.
    """
    h, top = config.camera.mount_height, config.pucks.height
    reach = config.table.length
    return reach * h / (h - top) if h > top else math.inf


def rgb_space(calibration: Calibration) -> spaces.Box:
    return spaces.Box(0, 255, (*calibration.shape, 3), dtype=np.uint8)


def labels_space(calibration: Calibration) -> spaces.Box:
    """Label codes from FLOOR (0) to the last puck colour's."""
    top = PUCK0 + len(calibration.colours) - 1
    return spaces.Box(0, top, calibration.shape, dtype=np.uint8)


class Observer:
    """Builds one agent's observation from what the sensor saw (``Simulation.sense``).

    Args:
        modes: the observation modes (``parse_obs``).
        calibration: the camera's tables.
        n_blobs: blobs in the percept vector.
        config: the trial's config.
    """

    def __init__(self, modes: tuple[str, ...], calibration: Calibration, n_blobs: int,
                 config: Config) -> None:
        self.modes = modes
        self.vector = PerceptVector(calibration, n_blobs, config)
        self.config = config
        made = {"rgb": rgb_space(calibration), "labels": labels_space(calibration),
                "percept": self.vector.space}
        self.space: spaces.Space = (made[modes[0]] if len(modes) == 1 else
                                    spaces.Dict({m: made[m] for m in modes}))
        #: whether the observation needs the label images (else the percepts suffice)
        self.needs_labels = "rgb" in modes or "labels" in modes
        self._photo: tuple[RenderTables, np.ndarray, np.ndarray] | None = None

    def rgb(self, labels: np.ndarray, state: WorldState, robot: int) -> np.ndarray:
        """The photo-like picture (H, W, 3) uint8 of robot ``robot``'s label image of
        ``state`` (the state it was rendered from)."""
        from patchsort.camera.look import photos  # (the kernel: only once an image is made)

        if self._photo is None:
            from patchsort.camera.cache import camera_for
            from patchsort.draw.palette import photo_palette

            cam = camera_for(self.config)
            self._photo = (cam.render_tables, cam.masked_surfaces,
                           photo_palette(self.config.pucks.colours))
        tables, masked, palette = self._photo
        pose = np.array([*state.robot_xy[robot], state.robot_heading[robot]])
        return photos(tables, masked, palette, labels, pose, state.puck_xy, state.puck_colour)

    def __call__(self, percept: Percept, labels: np.ndarray | None,
                 state: WorldState | None = None, robot: int = 0) -> object:
        """The observation of one robot: its percept and (H, W) label image; ``state``
        (the state sensed) and ``robot`` (its index) for the rgb image."""
        out: dict[str, object] = {}
        for m in self.modes:
            if m == "percept":
                out[m] = self.vector(percept)
            else:
                assert labels is not None, "image observations need the label images"
                if m == "rgb":
                    assert state is not None, "the rgb image needs the state sensed"
                    out[m] = self.rgb(labels, state, robot)
                else:
                    out[m] = labels.copy()
        return out[self.modes[0]] if len(self.modes) == 1 else out
