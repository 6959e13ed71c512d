"""Image regions defined on the floor, so any camera puts them where the paper's puts them.

The authors gave the backup zone BZ as pixels of their SRV-1 camera: rows 76-90 of the
160 x 120 image, 50 columns about its centre line (SPEC 3, from their code). Pixels mean
nothing to another lens, resolution or aspect ratio (a 1024 x 768 fisheye whose rows were
scaled from these put a held puck inside BZ), so BZ is the *floor* those pixels image:
the region of the floor, in cm about the camera, that the paper's camera (``REFERENCE``,
our refit of the SRV-1 lens and mounting, ``docs/fidelity/camera.md``) sees through BZ's
rectangle. A camera's BZ is then every pixel whose ray meets the floor there: the pixel's
floor point, seen from the reference camera placed where this camera is, falls inside
the rectangle. For the reference camera itself, at any resolution of its aspect, these are
exactly the rectangle's pixels (each pixel's floor point is seen back at its own centre,
half a pixel inside the rectangle's edges; ``tests/camera/test_zones.py`` pins the sets).

BZ counts pixels the own gripper hides (the code's hidden pixels count in BZ and never
show a puck), but never the *hole* through which the held puck is seen: a held puck is
never in BZ, whatever the camera.

The other regions were floor regions already (the avoidance zones are discs on the floor
ahead of the camera, the gripper's colour sample a disc on a held puck's top); the two
pixel distances of colour-seek become angles: ``angular_scale`` converts pixels of the
reference camera into pixels of another lens by their angular resolution at the image
centre.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from patchsort.camera.lens import Lens, lens_for
from patchsort.config import CameraConfig, ColourBackUpConfig, ConfigError

#: the paper's camera: the defaults of ``CameraConfig`` (our SRV-1 refit, 160 x 120)
REFERENCE = CameraConfig()


@lru_cache(maxsize=1)
def reference_lens() -> Lens:
    """The reference camera's lens."""
    return lens_for(REFERENCE)


def angular_scale(lens: Lens) -> float:
    """Pixels of ``lens`` per pixel of the reference camera, by their angular resolution
    at the image centre (1.0 for the reference lens; 2.0 at twice its resolution)."""
    return lens.px_per_rad / reference_lens().px_per_rad


def backup_zone(cb: ColourBackUpConfig, floor: np.ndarray, valid: np.ndarray,
                hole: np.ndarray) -> np.ndarray:
    """BZ of a camera (H, W) bool: the pixels whose ray meets the floor BZ images.

    Args:
        cb: BZ's rectangle in the reference camera's pixels.
        floor: (H, W, 2) where each pixel's ray meets the floor, relative to the camera's
            floor point (x ahead, y left, cm), NaN where it does not (the own body's
            hiding ignored).
        valid: pixels inside the image circle.
        hole: the own gripper's hole (the held puck's pixels), never in BZ.
    """
    centres = np.arange(REFERENCE.width) - reference_lens().projection.col0
    if not (np.abs(centres) < cb.bz_width / 2).any():
        raise ConfigError(f"controller.colour_back_up.bz_width: {cb.bz_width} px about the "
                          "paper camera's centre line holds no pixel centre; allowed: 2 or "
                          "more")
    # to a millionth of a pixel: a pixel centre on the rectangle's edge (at half the
    # reference resolution every other one is) falls on the side the edge rule puts it,
    # not on the side of its rounding error (rows include their last edge, columns neither)
    row, col = (np.round(v, 6) for v in reference_pixel(floor))
    with np.errstate(invalid="ignore"):
        inside = ((row > cb.bz_row_start - 0.5) & (row <= cb.bz_row_end + 0.5)
                  & (np.abs(col - reference_lens().projection.col0) < cb.bz_width / 2))
    return inside & valid & ~hole


def camera_frame(rel: np.ndarray, pitch: float) -> np.ndarray:
    """Camera-frame directions (..., 3) of points ``rel`` (..., 3) given relative to a
    camera pitched down by ``pitch`` (robot frame axes: x ahead, y left, z up)."""
    sp, cp = math.sin(pitch), math.cos(pitch)
    return np.stack([-rel[..., 1], -sp * rel[..., 0] - cp * rel[..., 2],
                     cp * rel[..., 0] - sp * rel[..., 2]], axis=-1)


def reference_box(cb: ColourBackUpConfig) -> tuple[float, float, float, float]:
    """BZ's rectangle in the reference camera's continuous pixel coordinates: rows
    (lo, hi), columns (lo, hi), at the pixels' outer edges."""
    col0 = reference_lens().projection.col0
    return (cb.bz_row_start - 0.5, cb.bz_row_end + 0.5, col0 - cb.bz_width / 2,
            col0 + cb.bz_width / 2)


def reference_pixel(floor: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(row, col) at which the reference camera, standing where the camera is, sees the
    floor points ``floor`` (..., 2), relative to the camera (NaN for NaN points and for
    points outside its image circle)."""
    ref = reference_lens()
    rel = np.stack([floor[..., 0], floor[..., 1],
                    np.full(floor.shape[:-1], -REFERENCE.mount_height)], axis=-1)
    cam = camera_frame(rel, math.radians(REFERENCE.pitch_deg))
    with np.errstate(invalid="ignore"):
        theta = np.arctan2(np.hypot(cam[..., 0], cam[..., 1]), cam[..., 2])
        row, col = ref.project(cam)
        seen = theta <= ref.fov / 2
    return np.where(seen, row, np.nan), np.where(seen, col, np.nan)
