"""Colour segmentation of real camera pixels: RGB image -> our label image (issue 22, part 2).

The renderer's label image stands for a perfect colour segmentation of the paper's camera
image (SPEC 2). A photo from a real robot is turned into the same label image here, so the
very sensor (``Sensor.percepts``) gives its blobs, BZ proportions and carried colour.

The colour model is one centroid per class in CIELAB (CIE 1976, D65 white) and one
tolerance, Delta E (Euclidean distance in Lab; CIE76). A pixel takes the class of its
nearest centroid when that centroid is within the tolerance, else the model's ``fallback``
class (the floor by default: shadows, puck sides and unknown colours are not pucks).
Lab, because its distances follow perceived colour differences much better than RGB's, so
one tolerance serves dark and light classes alike; nearest-centroid, because the classes
are few, well apart and (on the SRV-1 photos) each nearly one colour.

Floor and wall are told apart by colour: on the SRV-1 photos the table is cream and its rim
black (docs/fidelity/segment.md). Geometry decides what colour cannot (the rule the
renderer follows, SPEC 2; a render's labels above the horizon are only ROBOT or MASKED):

- pixels outside the image circle or on the own hull and gripper body
  (``Calibration.visible`` false) are MASKED;
- pixels whose ray meets no floor (above the horizon; ``Calibration.has_ground`` false)
  are MASKED unless they are a robot colour: pucks and the rim are lower than the camera
  and never image there, and what shows above the horizon on a photo is the room beyond
  the table, which the simulated world does not have.

``fit_colour_model`` fits a model to example images with known labels (our renders, or
photos with annotated pixels); the tolerance is chosen by measurement on the examples (see
its docstring). ``with_masks`` puts a real robot's gripper masks in place of ours. The
commands are ``patchsort fit-colours`` and ``patchsort perceive``. Plain vectorised
numpy: a 160 x 120 frame takes about 10 ms with six classes (measured), little beside a
photo's own cost, so no compiled kernel.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from patchsort.camera.calibration import Z_BZ, Z_GRIP, Calibration
from patchsort.config import ColourModelConfig
from patchsort.labels import FLOOR, MASKED, PUCK0, ROBOT, WALL

#: label value of an example pixel whose class is unknown (not used by the fit)
UNLABELLED = 255
#: (name, label) of the non-puck classes a colour model may hold (puck colours go by their
#: names) and of the labels it may fall back to
BACKGROUND = (("floor", FLOOR), ("wall", WALL), ("robot", ROBOT))
FALLBACK = (("floor", FLOOR), ("wall", WALL), ("masked", MASKED))


def fallback_code(name: str) -> int:
    """Label of a fallback class name (``floor``, ``wall`` or ``masked``)."""
    return next(code for n, code in FALLBACK if n == name)
#: tolerances (Delta E) tried by the fit
TOLERANCES = np.arange(1.0, 101.0)

_M = np.array([[0.4124564, 0.3575761, 0.1804375],
               [0.2126729, 0.7151522, 0.0721750],
               [0.0193339, 0.1191920, 0.9503041]])
_WHITE = np.array([0.95047, 1.0, 1.08883])
_C = np.arange(256) / 255.0
#: sRGB code -> linear light (the sRGB transfer function, IEC 61966-2-1)
_LINEAR = np.where(_C <= 0.04045, _C / 12.92, ((_C + 0.055) / 1.055) ** 2.4)


def srgb_to_lab(rgb: np.ndarray) -> np.ndarray:
    """CIELAB (D65) of 8-bit sRGB pixels (..., 3) uint8 -> (..., 3) float."""
    rgb = np.asarray(rgb)
    if rgb.dtype != np.uint8 or rgb.shape[-1:] != (3,):
        raise ValueError(f"srgb_to_lab: need (..., 3) uint8, got {rgb.shape} {rgb.dtype}")
    xyz = (_LINEAR[rgb] @ _M.T) / _WHITE
    d = 6.0 / 29.0
    f = np.where(xyz > d ** 3, np.cbrt(xyz), xyz / (3 * d * d) + 4.0 / 29.0)
    return np.stack([116.0 * f[..., 1] - 16.0, 500.0 * (f[..., 0] - f[..., 1]),
                     200.0 * (f[..., 1] - f[..., 2])], axis=-1)


@dataclass(frozen=True)
class ColourModel:
    """Per-class Lab centroids, one tolerance and the fallback label.

    Attributes:
        codes: (K,) label code of each class.
        centroids: (K, 3) Lab centroid of each class.
        tolerance: Delta E within which a pixel may take its nearest centroid's class.
        fallback: label of a pixel no centroid is within ``tolerance`` of.
    """

    codes: np.ndarray
    centroids: np.ndarray
    tolerance: float
    fallback: int = FLOOR

    @classmethod
    def from_config(cls, section: ColourModelConfig, colours: Sequence[str]) -> ColourModel:
        """The model of a config's ``[camera.colour_model]`` (class names: ``floor``,
        ``wall``, ``robot`` and the puck colours of ``colours``)."""
        codes, cents = [], []
        for name, lab in section.centroids.items():
            codes.append(class_code(name, colours))
            cents.append(lab)
        return cls(np.array(codes, dtype=np.uint8), np.array(cents, dtype=float).reshape(-1, 3),
                   float(section.tolerance), fallback_code(section.fallback))

    def to_config(self, colours: Sequence[str]) -> ColourModelConfig:
        """This model as a config section (centroids rounded to 0.01 Delta E)."""
        names = {code: name for name, code in BACKGROUND}
        names.update({PUCK0 + k: c for k, c in enumerate(colours)})
        fallback = next(name for name, code in FALLBACK if code == self.fallback)
        cents = {names[int(c)]: tuple(round(float(v), 2) + 0.0 for v in lab)
                 for c, lab in zip(self.codes, self.centroids, strict=True)}
        return ColourModelConfig(centroids=cents, tolerance=float(self.tolerance),
                                 fallback=fallback)  # type: ignore[arg-type]


def class_code(name: str, colours: Sequence[str]) -> int:
    """Label code of a colour-model class name."""
    for n, code in BACKGROUND:
        if n == name:
            return code
    if name in colours:
        return PUCK0 + list(colours).index(name)
    raise ValueError(f"camera.colour_model.centroids: {name!r} is neither floor, wall, robot "
                     f"nor one of pucks.colours {tuple(colours)}")


def classify(lab: np.ndarray, model: ColourModel,
             tolerance: float | None = None) -> np.ndarray:
    """Label of each Lab pixel (..., 3) by colour alone (nearest centroid within the
    tolerance, else the fallback)."""
    tol = model.tolerance if tolerance is None else tolerance
    d2 = ((lab[..., None, :] - model.centroids) ** 2).sum(-1)
    k = np.argmin(d2, axis=-1)
    near = np.take_along_axis(d2, k[..., None], axis=-1)[..., 0] <= tol * tol
    return np.where(near, model.codes[k], np.uint8(model.fallback)).astype(np.uint8)


def segment(rgb: np.ndarray, model: ColourModel, calibration: Calibration) -> np.ndarray:
    """Label image (H, W) uint8 of an RGB photo (H, W, 3) uint8 of ``calibration``'s camera:
    colour by ``model``, then the geometry rules of the module docstring."""
    if rgb.shape != (*calibration.shape, 3):
        raise ValueError(f"image is {rgb.shape[1]} x {rgb.shape[0]}, the camera "
                         f"{calibration.width} x {calibration.height}")
    labels = classify(srgb_to_lab(rgb), model)
    labels[~calibration.has_ground & (labels != ROBOT)] = MASKED
    labels[~calibration.visible] = MASKED
    return labels


def with_masks(calibration: Calibration, body: np.ndarray | None = None,
               hole: np.ndarray | None = None) -> Calibration:
    """``calibration`` with a real robot's own-gripper masks (H, W) bool in place of ours,
    as the authors' ``GridCalibration`` reads them (``gripperBody`` / ``gripperHole``).

    Our own-gripper mask is the code's 2-D pocket; the real gripper is wider and arches
    over the held puck (docs/fidelity/camera.md, section 2), so on a photo its blue body
    shows outside our mask and the held puck partly inside it. Given masks, they replace
    our whole own-body model, hull and pocket: ``body`` pixels (but the hole) are the
    masked ones, and every other pixel of the image circle whose ray points down and ahead
    has its ground point (for a pixel our model had hidden, its ground area is the Jacobian
    of its neighbours' ground points). The authors' calibration hides nothing but the
    masks (``GridCalibration.java`` lines 90-113), and their photos show floor that our
    hull, which hides the floor behind its front edge across the whole image, would hide:
    the near grid pucks, 5.08 cm ahead of the camera, lie partly there (keeping our hull
    loses a near puck on robot 115 at every resolution: ``docs/fidelity/segment.md``).
    The gripper rows
    (where a laden robot's blobs stop) start at the first row of body or hole, as the
    code's ``gripperHeight``, and ``hole`` pixels are the carried-colour sample
    (the code reads the carried puck off the hole, ``LocalMap.java`` line 300).
    """
    cal = calibration
    own = np.zeros(cal.shape, dtype=bool)
    for m in (body, hole):
        if m is not None:
            if m.shape != cal.shape:
                raise ValueError(f"mask is {m.shape[1]} x {m.shape[0]}, the camera "
                                 f"{cal.width} x {cal.height}")
            own |= m
    if not own.any():
        return cal
    hole = np.zeros_like(own) if hole is None else hole
    ray = cal.ray
    ahead = (ray[..., 2] < 0) & (ray[..., 0] > 0)
    t = np.where(ahead, cal.camera_height / np.where(ahead, -ray[..., 2], 1.0), np.nan)
    g = np.stack([cal.camera_x + t * ray[..., 0], t * ray[..., 1]], axis=-1)
    visible = cal.valid & (ray[..., 0] > 0) & ~(own & ~hole)
    has_ground = visible & ahead
    ground = np.where(has_ground[..., None], g, np.nan)
    (xr, xc), (yr, yc) = np.gradient(g[..., 0]), np.gradient(g[..., 1])
    jacobian = np.nan_to_num(np.abs(xr * yc - xc * yr))
    area = np.where(cal.has_ground, cal.ground_area, jacobian) * has_ground
    grip = np.flatnonzero(hole & cal.valid).astype(np.int64)
    zones = cal.zones.copy()
    if hole.any():
        zones &= np.uint8(~Z_GRIP & 0xFF)
        zones[grip] |= Z_GRIP
    bz = cal.bz & ~hole  # the held puck is never in BZ, with the real masks too
    zones[hole.ravel()] &= np.uint8(~Z_BZ & 0xFF)
    rows = np.zeros(cal.height, dtype=bool)
    rows[int(np.flatnonzero(own.any(axis=1))[0]):] = True
    return replace(cal, visible=visible, has_ground=has_ground, ground_area=area,
                   ground=ground, gripper_centre=grip if hole.any() else cal.gripper_centre,
                   gripper_rows=rows, zones=zones, bz=bz,
                   bz_index=np.flatnonzero(bz).astype(np.int64),
                   flat_ground=np.ascontiguousarray(np.nan_to_num(ground).reshape(-1, 2)),
                   flat_area=np.ascontiguousarray(area.ravel()),
                   flat_has_ground=np.ascontiguousarray(has_ground.ravel()))


@dataclass(frozen=True)
class FitReport:
    """What a fit measured: the pixels per class, their spread, the score by tolerance.

    Attributes:
        pixels: (K,) example pixels of each class (``ColourModel.codes`` order).
        spread: (K,) 95th percentile of the class's Delta E from its centroid.
        tolerances: the tolerances tried; ``scores`` the balanced accuracy of each.
        knee: the smallest tolerance scoring within 0.1 percentage point of the best.
    """

    pixels: np.ndarray
    spread: np.ndarray
    tolerances: np.ndarray
    scores: np.ndarray
    knee: float


def fit_colour_model(examples: Sequence[tuple[np.ndarray, np.ndarray]],
                     fallback: int = FLOOR) -> tuple[ColourModel, FitReport]:
    """Fit centroids and the tolerance to example images with known labels.

    Args:
        examples: (rgb (H, W, 3) uint8, labels (H, W) uint8) pairs; label ``UNLABELLED``
            and MASKED pixels are not used (masks come from the calibration).
        fallback: the label of pixels near no centroid.

    The centroid of a class is the mean Lab of its pixels. The tolerance is chosen by
    measurement on the examples: every Delta E of ``TOLERANCES`` is scored by the balanced
    accuracy (the mean over classes of the share of a class's pixels given their own
    label) of the colour-only labels; the score climbs to a knee and then stays flat (on
    the SRV-1 photos: 0.55 at 10, 0.85 at 25, 0.87 from 30 on). The tolerance is the knee
    (the smallest scoring within 0.1 percentage point of the best) or, if larger, the
    distance within which 95 % of every non-fallback class's example pixels lie of their
    centroid: so a class keeps nearly all pixels like its examples, and colours far from
    every class (tape, the room) fall back.
    """
    labs, labels = [], []
    for rgb, lab in examples:
        if rgb.shape[:2] != lab.shape:
            raise ValueError(f"example image {rgb.shape[:2]} and labels {lab.shape} differ")
        keep = (lab != UNLABELLED) & (lab != MASKED)
        labs.append(srgb_to_lab(rgb)[keep])
        labels.append(lab[keep])
    x, y = np.concatenate(labs), np.concatenate(labels)
    codes = np.unique(y)
    if codes.size == 0:
        raise ValueError("no labelled pixels to fit a colour model to")
    cents = np.array([x[y == c].mean(axis=0) for c in codes])
    spread = np.array([np.percentile(np.linalg.norm(x[y == c] - m, axis=1), 95)
                       for c, m in zip(codes, cents, strict=True)])
    pixels = np.array([(y == c).sum() for c in codes])
    model = ColourModel(codes.astype(np.uint8), cents, float(TOLERANCES[0]), fallback)
    scores = np.array([_balanced_accuracy(classify(x, model, t), y, codes) for t in TOLERANCES])
    good = TOLERANCES[scores >= scores.max() - 1e-3]
    own = codes != fallback
    tol = max(float(good[0]), float(spread[own].max()) if own.any() else 0.0)
    report = FitReport(pixels, spread, TOLERANCES, scores, float(good[0]))
    return ColourModel(model.codes, cents, tol, fallback), report


def _balanced_accuracy(got: np.ndarray, want: np.ndarray, codes: np.ndarray) -> float:
    return float(np.mean([(got[want == c] == c).mean() for c in codes]))
