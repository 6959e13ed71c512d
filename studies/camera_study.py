"""Camera fidelity study: refit the default fisheye to the SRV-1 grid data, render the held
puck and the gripper with the lens, and compare with the real masks (docs/fidelity/camera.md).

The real data are not part of this repository. Point the script at a directory holding one
sub-directory per robot (113..116) with the authors' ``phase1_160x120.csv``,
``gripperHole_160x120.png`` and ``gripperBody_160x120.png``:

    python studies/camera_study.py /path/to/srv1_grid_calib [--out docs/fidelity]

Frames: robot x forward, y left, z up; the camera sits at (dx, dy, height) (the code's
GridCalibration takes the camera as the origin: dx = dy = 0). Camera (OpenCV): x image
right, y image bottom, z optical axis. Lens: Kannala-Brandt r = f (theta + k1 theta^3)
(+ k2 theta^5 as a check only).
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.path import Path as Polygon  # noqa: E402
from scipy.optimize import least_squares  # noqa: E402

ROBOTS = ("113", "114", "115", "116")
W, H = 160, 120
PUCK_R, PUCK_H = 3.15, 0.6
POCKET_C, POCKET_R = 6.12, 3.6          # pocket arc centre (x) and radius
PUCK_BACK = 5.67                         # held puck centre when pushed to the pocket's back
GRIPPER_FRONT = POCKET_C + POCKET_R      # 9.72
HULL_FRONT = 2.52
BZ_ROWS = (76, 90)
BZ_WIDTH = 50


@dataclass(frozen=True)
class Cam:
    """Lens and mounting; angles in degrees, lengths in cm."""

    f: float = 52.0
    k1: float = -0.042
    k2: float = 0.0
    row0: float = 59.5
    col0: float = 79.5
    pitch: float = 5.0
    roll: float = 0.0
    yaw: float = 0.0
    height: float = 6.2
    dx: float = 0.0
    dy: float = 0.0


DEFAULT = Cam()
NAMES = tuple(Cam.__dataclass_fields__)


# ---- projection -------------------------------------------------------------------------

def _rotation(c: Cam) -> np.ndarray:
    """Matrix taking robot-frame vectors (from the camera) to camera-frame vectors."""
    y, p, r = (math.radians(a) for a in (c.yaw, c.pitch, c.roll))
    cy, sy, cp, sp, cr, sr = math.cos(y), math.sin(y), math.cos(p), math.sin(p), \
        math.cos(r), math.sin(r)
    unyaw = np.array([[cy, sy, 0], [-sy, cy, 0], [0, 0, 1]])
    pitch = np.array([[0, -1, 0], [-sp, 0, -cp], [cp, 0, -sp]])
    roll = np.array([[cr, -sr, 0], [sr, cr, 0], [0, 0, 1]])
    return roll @ pitch @ unyaw


def project(c: Cam, xyz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pixel (row, col) of robot-frame points ``xyz`` (N, 3)."""
    q = (xyz - (c.dx, c.dy, c.height)) @ _rotation(c).T
    rho = np.hypot(q[:, 0], q[:, 1])
    theta = np.arctan2(rho, q[:, 2])
    r = c.f * (theta + c.k1 * theta ** 3 + c.k2 * theta ** 5)
    s = r / np.maximum(rho, 1e-12)
    return c.row0 + s * q[:, 1], c.col0 + s * q[:, 0]


def pixel_rays(c: Cam) -> np.ndarray:
    """Robot-frame unit rays (H, W, 3) of every pixel centre (Newton-inverted lens)."""
    rows, cols = np.mgrid[0:H, 0:W].astype(float)
    dr, dc = rows - c.row0, cols - c.col0
    r = np.hypot(dr, dc)
    t = r / c.f
    for _ in range(30):
        t = t - (c.f * (t + c.k1 * t ** 3 + c.k2 * t ** 5) - r) / (
            c.f * (1 + 3 * c.k1 * t * t + 5 * c.k2 * t ** 4))
    s = np.sin(t) / np.maximum(r, 1e-12)
    cam = np.stack([dc * s, dr * s, np.cos(t)], axis=-1)
    return cam @ _rotation(c)  # inverse of an orthonormal matrix is its transpose


# ---- grid fit ---------------------------------------------------------------------------

def load_grid(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(pixels (N, 2) as (row, col), floor points (N, 2), is_grid_puck (N,)) of phase1.

    The last two lines at row 119, floor (2.54, +-3.175), are not pucks (under the gripper);
    they are flagged False.
    """
    a = np.loadtxt(path, delimiter=",", skiprows=1)
    puck = ~np.isclose(a[:, 2], 2.54)
    return a[:, [1, 0]], a[:, 2:4], puck


def puck_points(floor: np.ndarray, z: float) -> np.ndarray:
    """3-D points on the pucks' axes at height z."""
    return np.column_stack([floor, np.full(len(floor), z)])


@dataclass
class Fit:
    """Per-robot cameras, residual RMS (px) per robot and parameter standard errors."""

    cams: dict[str, Cam]
    rms: dict[str, float]
    sigma: dict[str, float]
    corr: np.ndarray
    labels: list[str]
    cost_rms: float


def fit(data: dict[str, tuple[np.ndarray, np.ndarray]], free: tuple[str, ...],
        shared: tuple[str, ...] = (), start: Cam = DEFAULT, z: float = PUCK_H) -> Fit:
    """Least-squares fit of the ``free`` parameters; those in ``shared`` are one value for all
    robots in ``data``, the rest one value per robot. Residuals in pixels."""
    robots = list(data)
    slots: list[tuple[str, str | None]] = []
    for n in free:
        slots += [(n, None)] if n in shared or len(robots) == 1 else [(n, r) for r in robots]
    x0 = np.array([getattr(start, n) for n, _ in slots])

    def cams(x: np.ndarray) -> dict[str, Cam]:
        out = {}
        for r in robots:
            kw = {n: v for (n, rr), v in zip(slots, x, strict=True) if rr in (None, r)}
            out[r] = replace(start, **kw)
        return out

    def resid(x: np.ndarray) -> np.ndarray:
        res = []
        for r, c in cams(x).items():
            pix, floor = data[r]
            row, col = project(c, puck_points(floor, z))
            res += [row - pix[:, 0], col - pix[:, 1]]
        return np.concatenate(res)

    sol = least_squares(resid, x0, x_scale="jac")
    res = sol.fun
    dof = max(1, len(res) - len(x0))
    cov = np.linalg.pinv(sol.jac.T @ sol.jac) * (res @ res / dof)
    sd = np.sqrt(np.diag(cov))
    corr = cov / np.outer(sd, sd)
    labels = [n if r is None else f"{n}[{r}]" for n, r in slots]
    out = cams(sol.x)
    rms = {}
    for r, c in out.items():
        pix, floor = data[r]
        row, col = project(c, puck_points(floor, z))
        rms[r] = float(np.sqrt(np.mean((row - pix[:, 0]) ** 2 + (col - pix[:, 1]) ** 2)))
    return Fit(out, rms, dict(zip(labels, sd, strict=True)), corr, labels,
               float(np.sqrt(np.mean(res ** 2) * 2)))


def rms_of(c: Cam, pix: np.ndarray, floor: np.ndarray, z: float = PUCK_H) -> float:
    """RMS image distance (px) between measured and projected puck centres."""
    row, col = project(c, puck_points(floor, z))
    return float(np.sqrt(np.mean((row - pix[:, 0]) ** 2 + (col - pix[:, 1]) ** 2)))


# ---- ray casting ------------------------------------------------------------------------

def hit_cylinder(o: np.ndarray, d: np.ndarray, cx: float, cy: float, rad: float,
                 z0: float, z1: float) -> np.ndarray:
    """Distance along rays ``d`` from ``o`` to a closed vertical cylinder (inf: miss)."""
    t = np.full(d.shape[:-1], np.inf)
    # top and bottom discs
    for zc in (z0, z1):
        with np.errstate(divide="ignore", invalid="ignore"):
            tt = (zc - o[2]) / d[..., 2]
        px, py = o[0] + tt * d[..., 0] - cx, o[1] + tt * d[..., 1] - cy
        ok = (tt > 0) & (px * px + py * py <= rad * rad)
        t = np.where(ok & (tt < t), tt, t)
    # side wall
    ox, oy = o[0] - cx, o[1] - cy
    a = d[..., 0] ** 2 + d[..., 1] ** 2
    b = 2 * (ox * d[..., 0] + oy * d[..., 1])
    cc = ox * ox + oy * oy - rad * rad
    disc = b * b - 4 * a * cc
    sq = np.sqrt(np.maximum(disc, 0))
    for tt in ((-b - sq) / (2 * a), (-b + sq) / (2 * a)):
        zz = o[2] + tt * d[..., 2]
        ok = (disc >= 0) & (tt > 0) & (zz >= z0) & (zz <= z1)
        t = np.where(ok & (tt < t), tt, t)
    return t


def gripper_outline() -> list[np.ndarray]:
    """The code's gripper as 2-D polylines: the pocket arc and the two shoulder wedges."""
    ang = np.radians(np.linspace(65, 295, 93))
    arc = np.column_stack([POCKET_C + POCKET_R * np.cos(ang), POCKET_R * np.sin(ang)])
    wedges = [np.array([[HULL_FRONT, s * 4.5], [7.62, s * 3.29], [HULL_FRONT, s * 5.7],
                        [HULL_FRONT, s * 4.5]]) for s in (1, -1)]
    return [arc, *wedges]


def gripper_footprint() -> Polygon:
    """The scoop as a solid plate: hull front to the wedges' outer edges, pocket cut out."""
    ang = np.radians(np.linspace(65, 295, 93))
    arc = np.column_stack([POCKET_C + POCKET_R * np.cos(ang), POCKET_R * np.sin(ang)])
    ring = np.vstack([[[7.62, 3.29], [HULL_FRONT, 5.7], [HULL_FRONT, -5.7], [7.62, -3.29]],
                      arc[::-1]])
    return Polygon(ring)


def hit_walls(o: np.ndarray, d: np.ndarray, lines: list[np.ndarray], h: float) -> np.ndarray:
    """Distance to thin vertical walls of height ``h`` standing on the polylines."""
    t = np.full(d.shape[:-1], np.inf)
    for line in lines:
        for (ax, ay), (bx, by) in zip(line[:-1], line[1:], strict=True):
            ex, ey = bx - ax, by - ay
            den = d[..., 0] * ey - d[..., 1] * ex
            with np.errstate(divide="ignore", invalid="ignore"):
                tt = ((ax - o[0]) * ey - (ay - o[1]) * ex) / den
                s = ((ax - o[0]) * d[..., 1] - (ay - o[1]) * d[..., 0]) / den
            zz = o[2] + tt * d[..., 2]
            ok = (tt > 0) & (s >= 0) & (s <= 1) & (zz >= 0) & (zz <= h)
            t = np.where(ok & (tt < t), tt, t)
    return t


def hit_plate(o: np.ndarray, d: np.ndarray, h: float) -> np.ndarray:
    """Distance to the solid scoop: its top at height ``h`` plus its outline walls."""
    with np.errstate(divide="ignore", invalid="ignore"):
        tt = (h - o[2]) / d[..., 2]
    p = np.stack([o[0] + tt * d[..., 0], o[1] + tt * d[..., 1]], -1).reshape(-1, 2)
    inside = gripper_footprint().contains_points(np.nan_to_num(p)).reshape(tt.shape)
    top = np.where((tt > 0) & inside, tt, np.inf)
    return np.minimum(top, hit_walls(o, d, gripper_outline(), h))


def origin(c: Cam) -> np.ndarray:
    return np.array([c.dx, c.dy, c.height])


def puck_mask(c: Cam, x: float, occluder: np.ndarray | None = None) -> np.ndarray:
    """Pixels whose centre ray hits a held puck centred at (x, 0) (before ``occluder``)."""
    t = hit_cylinder(origin(c), pixel_rays(c), x, 0.0, PUCK_R, 0.0, PUCK_H)
    return np.isfinite(t) & (t < (np.inf if occluder is None else occluder))


def body_mask(c: Cam, h: float, solid: bool) -> tuple[np.ndarray, np.ndarray]:
    """(mask, hit distances) of the gripper: thin walls or a solid plate of height ``h``."""
    o, d = origin(c), pixel_rays(c)
    t = hit_plate(o, d, h) if solid else hit_walls(o, d, gripper_outline(), h)
    return np.isfinite(t), t


def floor_x(c: Cam) -> np.ndarray:
    """Robot-frame floor x (cm) of every pixel (nan above the horizon)."""
    d = pixel_rays(c)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(d[..., 2] < 0, -c.height / d[..., 2], np.nan)
    return c.dx + t * d[..., 0]


def iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / max(1, (a | b).sum()))


def load_mask(path: Path) -> np.ndarray:
    img = mpimg.imread(path)
    return (img[..., 2] if img.ndim == 3 else img) > 0


def rows_of(m: np.ndarray) -> tuple[int, int, int]:
    """(first, last, count) of the rows containing mask pixels."""
    r = np.flatnonzero(m.any(axis=1))
    return (int(r.min()), int(r.max()), len(r)) if r.size else (-1, -1, 0)


# ---- report -----------------------------------------------------------------------------

def fmt(c: Cam) -> str:
    return ", ".join(f"{n}={getattr(c, n):.4g}" for n in NAMES)


def overlay(ax: plt.Axes, real: np.ndarray, model: np.ndarray, title: str) -> None:
    """Real mask in red, rendered in green, both in yellow."""
    img = np.zeros((H, W, 3))
    img[..., 0], img[..., 1] = real, model
    ax.imshow(img, interpolation="nearest")
    ax.set_title(title, fontsize=8)
    ax.set_xticks([])
    ax.set_yticks([])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data", type=Path, help="directory with one sub-directory per robot")
    ap.add_argument("--out", type=Path, default=Path("docs/fidelity"))
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    grid = {r: load_grid(args.data / r / "phase1_160x120.csv") for r in ROBOTS}
    data = {r: (p[k], f[k]) for r, (p, f, k) in grid.items()}
    extra = {r: (p[~k], f[~k]) for r, (p, f, k) in grid.items()}
    print(f"{sum(len(p) for p, _ in data.values())} puck centres; model point: puck axis at "
          f"z = {PUCK_H} (top face)")

    lens = ("f", "k1", "row0", "col0", "pitch", "roll")
    fits: dict[str, dict[str, Fit]] = {}
    print("\n== 1. per-robot fits (RMS px) ==")
    print("defaults (camera at origin): " + "  ".join(
        f"{r}: {rms_of(DEFAULT, *data[r]):.2f}" for r in ROBOTS))
    variants = {
        "A lens+pitch+roll": lens,
        "B +height": (*lens, "height"),
        "C +dx,dy": (*lens, "dx", "dy"),
        "D +height,dx,dy": (*lens, "height", "dx", "dy"),
        "E +yaw,height,dx,dy": (*lens, "yaw", "height", "dx", "dy"),
    }
    for name, free in variants.items():
        fits[name] = {r: fit({r: data[r]}, free) for r in ROBOTS}
        print(f"{name:22s}" + "  ".join(f"{r}: {fits[name][r].rms[r]:.2f}" for r in ROBOTS))
    for name in ("C +dx,dy", "D +height,dx,dy"):
        print(f"-- {name}")
        for r in ROBOTS:
            ft = fits[name][r]
            c = ft.cams[r]
            print(f"  {r}: {fmt(c)}  sd(dx)={ft.sigma['dx']:.2f} sd(dy)={ft.sigma['dy']:.2f}"
                  f" extra-point rms={rms_of(c, *extra[r]):.1f}")
        ft = fits[name]["113"]
        i = ft.labels.index("dx")
        print("  corr(dx, .) on 113: " + ", ".join(
            f"{lab}={ft.corr[i, j]:+.2f}" for j, lab in enumerate(ft.labels) if j != i))
    print("-- model point height (variant A, C): puck axis at z")
    for z in (0.0, PUCK_H / 2, PUCK_H, 1.5):
        a = [fit({r: data[r]}, lens, z=z).rms[r] for r in ROBOTS]
        cz = [fit({r: data[r]}, (*lens, "dx", "dy"), z=z) for r in ROBOTS]
        print(f"  z={z:.2f}: A " + " ".join(f"{v:.2f}" for v in a) + " | C " + " ".join(
            f"{f.rms[r]:.2f}(dx={f.cams[r].dx:+.2f})" for f, r in zip(cz, ROBOTS, strict=True)))

    print("\n== pooled fits (4 robots) ==")
    pool = ("f", "k1", "row0", "col0", "pitch")  # the project's lens has no roll
    one, off = (*pool, "height"), (*pool, "height", "dx")
    pp = ("row0", "col0")
    pooled = {
        "P1 one lens, camera at origin, h 6.2": fit(data, pool, shared=pool),
        "P2 one lens + height, camera at origin": fit(data, one, shared=one),
        "P2c P2 with col0 = 79.5": fit(data, tuple(n for n in one if n != "col0"),
                                       shared=one),
        "P3 P2 with own principal points": fit(data, one, shared=tuple(
            n for n in one if n not in pp)),
        "P4 shared f,k1,h; own pp,pitch,roll,dx,dy": fit(
            data, (*lens, "height", "dx", "dy"), shared=("f", "k1", "height")),
        "P5 one lens, camera at (dx, 0, 6.2)": fit(data, (*pool, "dx"), shared=(*pool, "dx")),
        "P6 one lens, camera at (dx, 0, h)": fit(data, off, shared=off),
        "P6c P6 with col0 = 79.5": fit(data, tuple(n for n in off if n != "col0"),
                                       shared=off),
        "P6pp P6 with own principal points": fit(data, off, shared=tuple(
            n for n in off if n not in pp)),
        "P7 P2 + k2 (richer lens, camera at origin)": fit(data, (*one, "k2"),
                                                          shared=(*one, "k2")),
    }
    for name, ft in pooled.items():
        c = ft.cams["113"]
        print(f"{name:44s} " + "  ".join(f"{r}: {ft.rms[r]:.2f}" for r in ROBOTS)
              + f"  | all {ft.cost_rms:.2f}\n    {fmt(c)}\n    sd: " + ", ".join(
                  f"{k}={v:.3g}" for k, v in ft.sigma.items() if "[" not in k))
        if "P4" in name:
            print("    dx: " + " ".join(f"{ft.cams[r].dx:+.2f}" for r in ROBOTS)
                  + "  dy: " + " ".join(f"{ft.cams[r].dy:+.2f}" for r in ROBOTS))
    sets = {
        "today": dict.fromkeys(ROBOTS, DEFAULT),
        "P2 origin": pooled["P2 one lens + height, camera at origin"].cams,
        "P6 offset": pooled["P6 one lens, camera at (dx, 0, h)"].cams,
        "own origin (B)": {r: fits["B +height"][r].cams[r] for r in ROBOTS},
        "own offset (D)": {r: fits["D +height,dx,dy"][r].cams[r] for r in ROBOTS},
    }
    for name, cams in sets.items():
        print(f"  {name:16s} extra points (2.54, +-3.175) RMS: " + " ".join(
            f"{r}:{rms_of(cams[r], *extra[r]):.1f}" for r in ROBOTS))

    print("\n== 2. masks (IoU with the real masks) ==")
    hole = {r: load_mask(args.data / r / "gripperHole_160x120.png") for r in ROBOTS}
    body = {r: load_mask(args.data / r / "gripperBody_160x120.png") for r in ROBOTS}
    for r in ROBOTS:
        print(f"real {r}: hole rows {rows_of(hole[r])}, body rows {rows_of(body[r])} "
              f"(gripperHeight = {rows_of(body[r])[2]})")
    renders: dict[tuple[str, str, str], np.ndarray] = {}
    for name, cams in sets.items():
        print(f"-- {name} (rows as (first, last, count) on robot 113)")
        for x in (PUCK_BACK, POCKET_C):
            ms = {r: puck_mask(cams[r], x) for r in ROBOTS}
            renders.update({(name, f"puck{x}", r): m for r, m in ms.items()})
            print(f"  puck at {x}: rows {rows_of(ms['113'])}; IoU " + " ".join(
                f"{r}:{iou(ms[r], hole[r]):.2f}" for r in ROBOTS))
        for solid in (False, True):
            for h in (1.0, 1.5, 2.0, 3.0):
                ms = {r: body_mask(cams[r], h, solid)[0] for r in ROBOTS}
                kind = "plate" if solid else "walls"
                renders.update({(name, f"{kind}{h}", r): m for r, m in ms.items()})
                print(f"  body {kind} h={h}: rows {rows_of(ms['113'])}; IoU " + " ".join(
                    f"{r}:{iou(ms[r], body[r]):.2f}" for r in ROBOTS))

    print("\n== BZ floor (rows 76-90, 50 px centred on the meridian) ==")
    for name, cams in sets.items():
        parts = []
        for r in (ROBOTS[:1] if name in ("today", "P2 origin", "P6 offset") else ROBOTS):
            c = cams[r]
            mer = int(round(c.col0 + 0.5))
            fx = floor_x(c)
            bz = fx[BZ_ROWS[0]:BZ_ROWS[1] + 1, mer - BZ_WIDTH // 2:mer + BZ_WIDTH // 2]
            lo, hi = float(np.nanmin(bz)), float(np.nanmax(bz))
            parts.append(f"{r}: {lo:.1f}..{hi:.1f} "
                         f"({lo - GRIPPER_FRONT:+.1f}..{hi - GRIPPER_FRONT:+.1f})")
        print(f"  {name:16s} floor x (beyond the gripper's front at {GRIPPER_FRONT}): "
              + "; ".join(parts))
    for name in ("today", "P2 origin", "P6 offset"):
        c = sets[name]["113"]
        ctr = floor_x(c)[:, int(round(c.col0 + 0.5))]
        print(f"  {name:16s} centre column row -> floor x: " + ", ".join(
            f"{k}:{ctr[k]:.1f}" for k in (65, 70, 76, 80, 86, 90, 95, 100, 110, 119)))

    # ---- figures
    show = [("today", "puck5.67", hole, "hole vs today's lens"),
            ("P2 origin", "puck5.67", hole, "hole vs P2 (origin)"),
            ("P6 offset", "puck5.67", hole, "hole vs P6 (offset)"),
            ("P2 origin", "plate2.0", body, "body vs P2, plate h=2"),
            ("P6 offset", "plate2.0", body, "body vs P6, plate h=2"),
            ("own offset (D)", "plate2.0", body, "body vs own D, plate h=2")]
    fig, axs = plt.subplots(len(show), 4, figsize=(11, 2.1 * len(show)))
    for j, (name, what, real, title) in enumerate(show):
        for i, r in enumerate(ROBOTS):
            m = renders[(name, what, r)]
            overlay(axs[j, i], real[r], m, f"{r} {title}: IoU {iou(m, real[r]):.2f}")
    fig.suptitle("red: real mask, green: rendered, yellow: both (held puck at the pocket back)")
    fig.tight_layout()
    fig.savefig(args.out / "camera_masks.png", dpi=80)

    fig, axs = plt.subplots(1, 4, figsize=(14, 3.4))
    for ax, r in zip(axs, ROBOTS, strict=True):
        ax.set_xlim(-0.5, W - 0.5)  # points only: the real frame stays out of the figure
        ax.set_ylim(H - 0.5, -0.5)
        ax.set_facecolor("0.25")
        pix, floor = data[r]
        for name, mk in (("today", "rx"), ("P2 origin", "c+"), ("P6 offset", "m+"),
                         ("own offset (D)", "y.")):
            row, col = project(sets[name][r], puck_points(floor, PUCK_H))
            ax.plot(col, row, mk, ms=5, label=name)
        ax.plot(pix[:, 1], pix[:, 0], "wo", mfc="none", ms=6, label="measured")
        ax.set_title(r, fontsize=9)
        ax.set_xticks([])
        ax.set_yticks([])
    axs[0].legend(fontsize=6, loc="upper left")
    fig.tight_layout()
    fig.savefig(args.out / "camera_grid.png", dpi=90)


if __name__ == "__main__":
    main()
