"""Fisheye lens models: pixel <-> ray in the camera frame (SPEC 2).

Two models, one interface:

- ``KannalaBrandt`` (OpenCV fisheye), the default: the distance of a pixel from the
  principal point is ``r = f * (theta + k1 * theta**3)``, theta the angle between the ray and
  the optical axis. Defaults are our refit to the authors' SRV-1 grid calibrations with
  the camera as the robot's origin (f = 56.6 px/rad at 160 px width, k1 = -0.049,
  principal point (79.5, 54.4); docs/fidelity/camera.md).
- ``OCamCalib`` (Scaramuzza's polynomial model), read from a ``calib_results.txt`` exactly
  as the toolbox writes it, so a user with a real calibration can plug it in. The paper
  calibrated its lens with this toolbox (III-A).

Camera frame (OpenCV): x to the image right, y to the image bottom, z along the optical
axis. Pixel centres sit at integer (row, col); the image centre of a W x H image is
((H-1)/2, (W-1)/2). Every model also exposes its forward map as a radial polynomial plus an
affine part (``Projection``), which the compiled renderer evaluates to bound objects.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from patchsort.config import CameraConfig, ConfigError


@dataclass(frozen=True)
class Projection:
    """Forward map, flat for the compiled kernels.

    ``r = sum(coef[i] * (theta - theta0)**i)``; with ``a = r * y/rho`` (toward the image
    bottom) and ``b = r * x/rho`` (toward the right): ``row = c*a + d*b + row0`` and
    ``col = e*a + b + col0`` (OCamCalib's affine convention; identity for Kannala-Brandt).
    """

    coef: np.ndarray
    theta0: float
    row0: float
    col0: float
    c: float = 1.0
    d: float = 0.0
    e: float = 0.0


class Lens(ABC):
    """A central camera: ``rays`` (pixel -> unit ray) and ``project`` (ray -> pixel)."""

    width: int
    height: int
    fov: float  # image-circle field of view, radians
    projection: Projection

    @abstractmethod
    def rays(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """Unit rays (..., 3) in the camera frame of pixel centres (rows, cols)."""

    def project(self, xyz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pixel (row, col) of camera-frame directions ``xyz`` (..., 3)."""
        p = self.projection
        x, y, z = xyz[..., 0], xyz[..., 1], xyz[..., 2]
        rho = np.hypot(x, y)
        theta = np.arctan2(rho, z)
        r = np.polynomial.polynomial.polyval(theta - p.theta0, p.coef)
        safe = np.where(rho > 0, rho, 1.0)
        a = np.where(rho > 0, r * y / safe, 0.0)
        b = np.where(rho > 0, r * x / safe, 0.0)
        return p.c * a + p.d * b + p.row0, p.e * a + b + p.col0

    @property
    def px_per_rad(self) -> float:
        """Angular resolution at the image centre: pixels per radian off the optical axis
        (``f`` for Kannala-Brandt)."""
        p = self.projection
        poly = np.polynomial.polynomial
        slope = poly.polyval(-p.theta0, poly.polyder(p.coef))
        return abs(float(slope))

    def theta(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """Angle of each pixel's ray from the optical axis."""
        return np.arccos(np.clip(self.rays(rows, cols)[..., 2], -1.0, 1.0))


class KannalaBrandt(Lens):
    """OpenCV fisheye with one distortion term: ``r = f * (theta + k1 * theta**3)``."""

    def __init__(self, width: int, height: int, f: float, k1: float, fov: float,
                 centre: tuple[float, float] | None = None) -> None:
        self.width, self.height, self.f, self.k1, self.fov = width, height, f, k1, fov
        row0, col0 = centre if centre is not None else ((height - 1) / 2, (width - 1) / 2)
        self.row0, self.col0 = float(row0), float(col0)
        self.projection = Projection(np.array([0.0, f, 0.0, f * k1]), 0.0, self.row0, self.col0)

    @classmethod
    def from_config(cls, cam: CameraConfig) -> KannalaBrandt:
        """The lens of ``cam``, focal length and principal point scaled with the width."""
        s = cam.scale
        centre = None
        if cam.principal_point is not None:
            col, row = cam.principal_point
            centre = ((row + 0.5) * s - 0.5, (col + 0.5) * s - 0.5)
        lens = cls(cam.width, cam.height, cam.focal * s, cam.k1, math.radians(cam.fov_deg), centre)
        lens.check()
        return lens

    def check(self) -> None:
        """The radial map must rise over the whole image circle, or pixels would alias."""
        t = self.fov / 2
        if 1 + 3 * self.k1 * t * t <= 0 or t + self.k1 * t ** 3 <= 0:
            limit = math.degrees(2 * math.sqrt(-1 / (3 * self.k1))) if self.k1 < 0 else 360
            raise ConfigError(f"camera.fov_deg: {math.degrees(self.fov):g} is beyond what the "
                              f"lens (k1 = {self.k1:g}) can image; allowed < {limit:.0f}")

    def radius(self, theta: np.ndarray) -> np.ndarray:
        return self.f * (theta + self.k1 * theta ** 3)

    def theta_of_radius(self, r: np.ndarray) -> np.ndarray:
        """Invert ``radius`` by Newton's method (monotonic on the image circle)."""
        t = np.asarray(r, dtype=float) / self.f
        for _ in range(30):
            t = t - (self.radius(t) - r) / (self.f * (1 + 3 * self.k1 * t * t))
        return t

    def rays(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        dy = np.asarray(rows, dtype=float) - self.row0
        dx = np.asarray(cols, dtype=float) - self.col0
        r = np.hypot(dx, dy)
        theta = self.theta_of_radius(r)
        s = np.where(r > 0, np.sin(theta) / np.where(r > 0, r, 1.0), 0.0)
        return np.stack([dx * s, dy * s, np.cos(theta)], axis=-1)


class OCamCalib(Lens):
    """Scaramuzza's model as in the toolbox's ``cam2world`` / ``world2cam``.

    Args:
        pol: direct polynomial (``ss``), ascending: z(rho) of the ray (x_row, y_col, z).
        invpol: inverse polynomial, ascending in theta' = atan(z / rho): rho(theta').
        centre: (row, col) of the distortion centre, 0-based.
        affine: (c, d, e).
        size: (height, width) of the calibrated images.
    """

    def __init__(self, pol: np.ndarray, invpol: np.ndarray, centre: tuple[float, float],
                 affine: tuple[float, float, float], size: tuple[int, int], fov: float) -> None:
        self.pol, self.invpol = np.asarray(pol, float), np.asarray(invpol, float)
        self.row0, self.col0 = centre
        self.c, self.d, self.e = affine
        self.height, self.width = size
        self.fov = fov
        self.projection = Projection(self.invpol, math.pi / 2, self.row0, self.col0,
                                     self.c, self.d, self.e)

    def scaled(self, width: int, height: int) -> OCamCalib:
        """The same lens at another resolution of the same aspect (pixels scale by s)."""
        s = width / self.width
        if abs(height - self.height * s) > 0.5:
            raise ConfigError(f"camera: {width} x {height} does not have the aspect of the "
                              f"calibration file ({self.width} x {self.height})")
        pol = self.pol * s ** (1 - np.arange(len(self.pol)))
        centre = ((self.row0 + 0.5) * s - 0.5, (self.col0 + 0.5) * s - 0.5)
        return OCamCalib(pol, self.invpol * s, centre, (self.c, self.d, self.e),
                         (height, width), self.fov)

    @property
    def px_per_rad(self) -> float:
        """At the centre a ray is (rho, -ss[0]): rho / |ss[0]| radians off the axis."""
        return abs(float(self.pol[0]))

    def rays(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        u = np.asarray(rows, dtype=float) - self.row0
        v = np.asarray(cols, dtype=float) - self.col0
        invdet = 1.0 / (self.c - self.d * self.e)
        xp = invdet * (u - self.d * v)
        yp = invdet * (-self.e * u + self.c * v)
        zp = np.polynomial.polynomial.polyval(np.hypot(xp, yp), self.pol)
        ray = np.stack([yp, xp, -zp], axis=-1)  # toolbox z points away from the scene
        return ray / np.linalg.norm(ray, axis=-1, keepdims=True)


# ---- calib_results.txt -----------------------------------------------------------------

_HEADERS = (
    "#polynomial coefficients for the DIRECT mapping function (ocam_model.ss in MATLAB). "
    "These are used by cam2world",
    "#polynomial coefficients for the inverse mapping function (ocam_model.invpol in MATLAB). "
    "These are used by world2cam",
    '#center: "row" and "column", starting from 0 (C convention)',
    '#affine parameters "c", "d", "e"',
    '#image size: "height" and "width"',
)


def read_ocamcalib(path: str | Path, fov: float) -> OCamCalib:
    """Read a toolbox ``calib_results.txt``; any problem is one ``ConfigError`` line."""
    where = f"camera.ocamcalib_file: {path}"
    try:
        text = Path(path).read_text()
    except (OSError, UnicodeDecodeError) as err:
        raise ConfigError(f"{where}: cannot read ({err.__class__.__name__}: "
                          f"{getattr(err, 'strerror', None) or err})") from None
    rows = [ln.split() for ln in text.splitlines() if ln.strip() and not ln.lstrip()
            .startswith("#")]
    if len(rows) != 5:
        raise ConfigError(f"{where}: expected 5 data lines (pol, invpol, centre, affine, size), "
                          f"found {len(rows)}")
    try:
        nums = [[float(x) for x in row] for row in rows]
    except ValueError as err:
        raise ConfigError(f"{where}: not a number: {err}") from None
    pol_line, inv_line, centre, affine, size = nums
    for name, line in (("direct polynomial", pol_line), ("inverse polynomial", inv_line)):
        if not line or line[0] != int(line[0]) or int(line[0]) != len(line) - 1 or line[0] < 1:
            raise ConfigError(f"{where}: {name}: the leading count must equal the number of "
                              "coefficients after it")
    if len(centre) != 2 or len(affine) != 3 or len(size) != 2:
        raise ConfigError(f"{where}: centre needs 2 numbers, affine 3, image size 2")
    h, w = size
    if h != int(h) or w != int(w) or h < 1 or w < 1:
        raise ConfigError(f"{where}: image size must be two positive integers")
    if affine[0] - affine[1] * affine[2] == 0 or pol_line[1] >= 0:
        raise ConfigError(f"{where}: degenerate model (c - d*e = 0 or ss[0] >= 0)")
    return OCamCalib(np.array(pol_line[1:]), np.array(inv_line[1:]), (centre[0], centre[1]),
                     (affine[0], affine[1], affine[2]), (int(h), int(w)), fov)


def write_ocamcalib(lens: OCamCalib, path: str | Path) -> None:
    """Write ``lens`` as the toolbox writes ``calib_results.txt``."""
    def poly(c: np.ndarray) -> str:
        return f"{len(c)} " + " ".join(f"{v:.12e}" for v in c) + " "

    parts = [_HEADERS[0], "", poly(lens.pol), "", _HEADERS[1], "", poly(lens.invpol), "",
             _HEADERS[2], "", f"{lens.row0:.12f} {lens.col0:.12f}", "", _HEADERS[3], "",
             f"{lens.c:.12f} {lens.d:.12f} {lens.e:.12f}", "", _HEADERS[4], "",
             f"{lens.height} {lens.width}", ""]
    Path(path).write_text("\n".join(parts))


def ocamcalib_from_kannala_brandt(kb: KannalaBrandt, degree: int = 8) -> OCamCalib:
    """The Scaramuzza model of a Kannala-Brandt lens (for round trips and for users).

    The inverse polynomial is exact (a cubic in theta' = theta - pi/2). The direct one,
    z(rho) = -rho / tan(theta(rho)), is a least-squares fit with the toolbox's a1 = 0.
    """
    t = np.polynomial.Polynomial([math.pi / 2, 1.0])  # theta as a polynomial in theta'
    invpol = (kb.f * t + kb.f * kb.k1 * t ** 3).coef
    r_max = 1.1 * float(kb.radius(np.array(kb.fov / 2)))
    rho = np.linspace(1e-6, r_max, 2000)
    z = -rho / np.tan(kb.theta_of_radius(rho))
    x = rho / r_max
    powers = [0, *range(2, degree + 1)]
    basis = np.stack([x ** p for p in powers], axis=1)
    coef, *_ = np.linalg.lstsq(basis, z, rcond=None)
    pol = np.zeros(degree + 1)
    for p, c in zip(powers, coef, strict=True):
        pol[p] = c / r_max ** p
    return OCamCalib(pol, invpol, (kb.row0, kb.col0), (1.0, 0.0, 0.0), (kb.height, kb.width),
                     kb.fov)


def lens_for(cam: CameraConfig) -> Lens:
    """The lens a camera config describes, at the config's resolution."""
    if cam.model == "ocamcalib":
        if cam.ocamcalib_file is None:
            raise ConfigError("camera.ocamcalib_file: required when camera.model = 'ocamcalib'")
        return read_ocamcalib(cam.ocamcalib_file, math.radians(cam.fov_deg)).scaled(
            cam.width, cam.height)
    return KannalaBrandt.from_config(cam)
