"""Self-view study: the pucks' height measured on the SRV-1 grid photos, and the robot's view
of the puck it holds against the real ``gripperHole`` masks (issue 22, part 3;
docs/fidelity/selfview.md).

The real data are not part of this repository. Point the script at the folder holding one
sub-directory per robot (113..116, or the authors' 192.168.0.113..116) with the authors'
``grid_640x480.jpg``, ``phase1_640x480.csv``, ``phase1_160x120.csv`` and
``gripperHole_160x120.png`` (BOTSlab/PuckSwarm ``data/srv1/grid_calib``):

    python studies/selfview_study.py /path/to/grid_calib [--out docs/fidelity] [--no-figures]

The figures hold our renders and numbers only, no pixel of a photo or of a real mask.

1. Puck height. Per robot, fit D of ``camera_study`` (lens, pitch, roll, height, dx, dy)
   to the 640 x 480 clicks with the model point on the pucks' top plane: the fit pins the
   camera above that plane, whatever the height (a model point at z moves the fitted
   height by exactly z). For each grid puck of the three nearer rows, the photo is sampled
   along the image of the puck's axis (through its clicked centre, 0.25 px steps, CIELAB),
   and a piecewise-constant profile is fitted below the coloured top: the white ring of the
   top, the side, an optional dark line (0-3 px: the puck's bottom edge or its contact
   shadow), the floor. The *band* is the side's length in px, from the top's near rim to
   the middle of the dark line. For a cylinder of radius 3.15 and height h the lens
   predicts the same two edges (the top disc's and the bottom's silhouette along the same
   image line, by bisection); h is fitted by least squares over pucks, per robot and
   pooled. Left out: pucks whose bottom edge is seen against the gripper's blue body or
   another puck's top (the gripper hides the near pucks' bottom) and profiles without a
   side darker than both the ring and the floor (no band to measure).
2. Self-view. Candidate images of the held puck from the robot config (pocket centre 6.12
   ahead of the code's origin, radius 3.6; puck radius 3.15 and height h) are computed with
   each robot's own fits (``camera_study``'s B, camera at the origin, and D, offset) and
   with the project's cameras, and compared with the real gripperHole by IoU; the
   project's ``camera.self_view`` options are checked against the study's own masks.
3. What the measured height would change at the default camera: the derived thresholds
   and a lone puck's blob areas (``camera.thresholds``, ``camera.puck_area``).
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass, replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from PIL import Image  # noqa: E402
from scipy.optimize import minimize_scalar  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import camera_study as cs  # noqa: E402

from patchsort import Config  # noqa: E402
from patchsort.camera.cache import camera_for  # noqa: E402
from patchsort.camera.calibration import _pocket, build_calibration  # noqa: E402
from patchsort.camera.segment import srgb_to_lab  # noqa: E402
from patchsort.world.bodies import RobotGeometry  # noqa: E402

ROBOTS = cs.ROBOTS
R_PUCK = 3.15
POCKET_C, POCKET_R = cs.POCKET_C, cs.POCKET_R
STEP = 0.25            # px between profile samples
DARK_MAX = 3.0         # px: longest dark line between a puck's side and the floor
FREE_D = ("f", "k1", "row0", "col0", "pitch", "roll", "height", "dx", "dy")
#: recommendation 2 of docs/fidelity/camera.md: the physical 2 cm offset (P6, col0 kept)
OFFSET_CAMERA = {"robots.camera_setback": 0.52, "robots.gripper_offset": 4.12,
                 "camera.mount_height": 7.58, "camera.focal": 52.64, "camera.k1": -0.042,
                 "camera.principal_point": [79.5, 56.3], "camera.pitch_deg": 4.2}


def robot_dir(data: Path, robot: str) -> Path:
    return data / robot if (data / robot).is_dir() else data / f"192.168.0.{robot}"


# ---- 1. puck height ---------------------------------------------------------------------

def rays_at(c: cs.Cam, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """Robot-frame unit rays of pixel coordinates (any shape) of camera ``c``."""
    dr, dc = rows - c.row0, cols - c.col0
    r = np.hypot(dr, dc)
    t = r / c.f
    for _ in range(12):  # Newton from the equidistant angle: converged to rounding
        t = t - (c.f * (t + c.k1 * t ** 3) - r) / (c.f * (1 + 3 * c.k1 * t * t))
    s = np.sin(t) / np.maximum(r, 1e-12)
    return np.stack([dc * s, dr * s, np.cos(t)], axis=-1) @ cs._rotation(c)


def bilinear(img: np.ndarray, r: np.ndarray, c: np.ndarray) -> np.ndarray:
    r0 = np.clip(np.floor(r).astype(int), 0, img.shape[0] - 2)
    c0 = np.clip(np.floor(c).astype(int), 0, img.shape[1] - 2)
    fr, fc = (r - r0)[..., None], (c - c0)[..., None]
    return (img[r0, c0] * (1 - fr) * (1 - fc) + img[r0 + 1, c0] * fr * (1 - fc)
            + img[r0, c0 + 1] * (1 - fr) * fc + img[r0 + 1, c0 + 1] * fr * fc)


@dataclass
class Puck:
    """One grid puck's measured edges along its axis line (px from the clicked centre)."""

    robot: str
    index: int
    x: float
    y: float
    start: tuple[float, float]   # predicted top centre (row, col) on the model's line
    u: np.ndarray                # the image direction of the puck's axis, downward
    rim: float                   # the top's near rim (ring -> side)
    side_end: float              # the side's end (the dark line's start)
    floor: float                 # the floor's start (the dark line's end)
    far: float                   # the top's far rim (floor -> ring), the cross-check
    ok: bool
    why: str
    table: np.ndarray | None = None  # predicted edges by height (``tabulate``)

    @property
    def bottom(self) -> float:
        return 0.5 * (self.side_end + self.floor)


def top_camera(data: Path, robot: str) -> tuple[cs.Cam, float]:
    """Fit D at 640 x 480 with the model point on the top plane (z = 0): the camera's
    height is then its height above the pucks' tops. Returns (camera, RMS px)."""
    pix, floor, k = cs.load_grid(robot_dir(data, robot) / "phase1_640x480.csv")
    start = replace(cs.DEFAULT, f=208.0, row0=239.5, col0=319.5)
    ft = cs.fit({robot: (pix[k], floor[k])}, FREE_D, start=start, z=0.0)
    return ft.cams[robot], ft.rms[robot]


def with_height(c: cs.Cam, h: float) -> cs.Cam:
    """The camera of a top-plane fit for pucks of height h (floor at z = 0)."""
    return replace(c, height=c.height + h)


#: puck heights (cm) at which the predicted edges are tabulated (then interpolated)
H_GRID = np.round(np.arange(0.2, 2.61, 0.2), 2)
FINE = 0.05  # px between the samples of a predicted profile


def predicted_edges(c_top: cs.Cam, p: Puck, h: float) -> tuple[float, float, float]:
    """(far rim, near rim, bottom) of a puck of height h along its image line, px from
    the predicted top centre: the ends of the top disc's interval of the line and of the
    silhouette's (one interval each: the puck is convex), sampled every ``FINE`` px."""
    c = with_height(c_top, h)
    o = cs.origin(c)
    s = np.arange(-70.0, 90.0, FINE)
    d = rays_at(c, p.start[0] + s * p.u[0], p.start[1] + s * p.u[1])
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (h - o[2]) / d[:, 2]
    top = (t > 0) & (np.hypot(o[0] + t * d[:, 0] - p.x, o[1] + t * d[:, 1] - p.y) <= R_PUCK)
    hit = top | np.isfinite(cs.hit_cylinder(o, d, p.x, p.y, R_PUCK, 0.0, h))
    on_top = np.flatnonzero(top)
    far, near = s[on_top[0]] - FINE / 2, s[on_top[-1]] + FINE / 2
    below = np.flatnonzero(~hit & (s > near))
    return float(far), float(near), float(s[below[0]] - FINE / 2)


def tabulate(c_top: cs.Cam, p: Puck) -> None:
    """Fill ``p.table``: its predicted edges at each height of ``H_GRID``."""
    p.table = np.array([predicted_edges(c_top, p, h) for h in H_GRID])


def predicted(p: Puck, h: float) -> np.ndarray:
    """(far rim, near rim, bottom) at height h, interpolated in ``p.table``."""
    return np.array([np.interp(h, H_GRID, p.table[:, k]) for k in range(3)])


def _costs(p: np.ndarray) -> np.ndarray:
    """(n+1, n+1) squared error of one constant piece fitted to p[a:b] (at [a, b])."""
    n = len(p)
    c1 = np.vstack([np.zeros(p.shape[1]), np.cumsum(p, 0)])
    c2 = np.concatenate([[0.0], np.cumsum((p * p).sum(1))])
    a, b = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
    s = c1[b] - c1[a]
    with np.errstate(invalid="ignore"):
        return (c2[b] - c2[a]) - (s * s).sum(-1) / np.maximum(b - a, 1)


def _segments(p: np.ndarray, dark_max: int) -> tuple[int, int, int]:
    """Breakpoints (i, j, k) of the best fit of four constant pieces to the profile
    p (n, 3): [0, i) ring, [i, j) side, [j, k) dark (0..dark_max samples), [k, n) floor;
    the ring at least 2 samples, the side 4, the floor 2."""
    n = len(p)
    cost = _costs(p)
    i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
    best = (np.inf, 0, 0, 0)
    for dk in range(dark_max + 1):
        k = np.minimum(j + dk, n)
        total = cost[0, i] + cost[i, j] + cost[j, k] + cost[k, n]
        total = np.where((i >= 2) & (j >= i + 4) & (j + dk <= n - 2), total, np.inf)
        q = np.unravel_index(np.argmin(total), total.shape)
        if total[q] < best[0]:
            best = (float(total[q]), int(q[0]), int(q[1]), int(q[1]) + dk)
    return best[1], best[2], best[3]


def _step(p: np.ndarray) -> int:
    """Breakpoint of the best fit of two constant pieces to p (n, 3)."""
    n = len(p)
    c1 = np.vstack([np.zeros(p.shape[1]), np.cumsum(p, 0)])
    c2 = np.concatenate([[0.0], np.cumsum((p * p).sum(1))])
    i = np.arange(2, n - 1)
    s1, s2 = c1[i], c1[n] - c1[i]
    tot = c2[n] - (s1 * s1).sum(-1) / i - (s2 * s2).sum(-1) / (n - i)
    return int(i[np.argmin(tot)])


def _crossing(ss: np.ndarray, chroma: np.ndarray, j: int, step: int) -> float:
    """Where the chroma falls through 25 walking from sample j by ``step`` (+-1)."""
    while chroma[j] >= 25:
        j += step
    return float(ss[j - step] + step * STEP * (chroma[j - step] - 25)
                 / (chroma[j - step] - chroma[j]))


def measure_pucks(data: Path, robot: str, c_top: cs.Cam) -> list[Puck]:
    """The edges of the grid pucks of the three nearer rows (module docstring)."""
    d = robot_dir(data, robot)
    pix, floor, _ = cs.load_grid(d / "phase1_640x480.csv")
    lab = srgb_to_lab(np.asarray(Image.open(d / "grid_640x480.jpg").convert("RGB")))
    out = []
    ss = np.arange(-80.0, 100.0, STEP)
    for i in range(7, 28):
        if i == 24:  # the held puck
            continue
        x, y = floor[i]
        (r0, r1), (q0, q1) = cs.project(c_top, np.array([[x, y, 0.0], [x, y, -1.0]]))
        u = np.array([r1 - r0, q1 - q0]) / math.hypot(r1 - r0, q1 - q0)
        prof = bilinear(lab, pix[i][0] + ss * u[0], pix[i][1] + ss * u[1])
        chroma = np.hypot(prof[:, 1], prof[:, 2])
        j0 = int(np.searchsorted(ss, 0.0))
        if chroma[j0] < 25:  # the click is not on the coloured top
            continue
        near_c, far_c = _crossing(ss, chroma, j0, 1), _crossing(ss, chroma, j0, -1)
        p = Puck(robot, i, float(x), float(y), (float(r0), float(q0)), u, 0, 0, 0, 0,
                 True, "")
        tabulate(c_top, p)
        # window: from the coloured top's near edge to past the bottom of a 2.5 cm puck,
        # cut where the gripper's blue body or another puck's top begins
        _, rim06, _ = predicted(p, 0.6)
        _, rim10, _ = predicted(p, 1.0)
        _, _, bot25 = predicted(p, 2.5)
        a = int(np.searchsorted(ss, near_c + 1.0))
        b = int(np.searchsorted(ss, near_c + (bot25 - rim06) + 4.0))
        blue = (prof[:, 2] < -15) & (chroma > 20)
        other = np.flatnonzero((blue | (chroma > 25))[a:b])
        b = a + int(other[0]) if other.size else b
        seg = prof[a:b]
        i1, i2, i3 = _segments(seg, int(DARK_MAX / STEP))
        p.rim, p.side_end, p.floor = (float(ss[a + k] - STEP / 2) for k in (i1, i2, i3))
        ring, side, after = seg[:i1, 0].mean(), seg[i1:i2, 0].mean(), seg[i3:, 0].mean()
        # the far rim: floor -> ring, within half the top's image radius beyond the
        # coloured top
        fa = int(np.searchsorted(ss, far_c - 0.5 * rim10 - 2.0))
        fb = int(np.searchsorted(ss, far_c - 0.5))
        p.far = float(ss[fa + _step(prof[fa:fb])] - STEP / 2)
        if len(seg) - i3 < 1.5 / STEP:
            p.ok, p.why = False, "bottom against the gripper or a puck top (no floor seen)"
        elif not (ring - side > 4 and after - side > 4):
            p.ok, p.why = False, "no side darker than ring and floor"
        out.append(p)
    return out


def fit_height(pucks: list[Puck], edge: str = "bottom", rim: str = "rim"
               ) -> tuple[float, float, float, np.ndarray]:
    """Least-squares h of the bands (``edge`` - ``rim``) of ``pucks``: (h, sd, RMS px,
    residuals px); sd from the residuals and the bands' slope d band / d h."""
    k = 1 if rim == "rim" else 0
    meas = np.array([getattr(p, edge) - getattr(p, rim) for p in pucks])

    def pred(h: float) -> np.ndarray:
        return np.array([q[2] - q[k] for q in (predicted(p, h) for p in pucks)])

    h = float(minimize_scalar(lambda h: float(((meas - pred(h)) ** 2).sum()),
                              bounds=(0.2, 2.6), method="bounded",
                              options={"xatol": 1e-4}).x)
    res = meas - pred(h)
    slope = (pred(h + 0.05) - pred(h - 0.05)) / 0.1
    sd = float(np.sqrt((res ** 2).sum() / max(1, len(res) - 1)) / np.sqrt((slope ** 2).sum()))
    return h, sd, float(np.sqrt(np.mean(res ** 2))), res


# ---- 2. self-view -----------------------------------------------------------------------

@dataclass
class View:
    """One camera's pixel rays (H, W, 3), its position, the pocket centre's x (same frame)
    and the image circle."""

    name: str
    ray: np.ndarray
    origin: np.ndarray
    pocket_x: float
    valid: np.ndarray


def cam_view(name: str, c: cs.Cam, h: float) -> View:
    """A ``camera_study`` fit (top-face model point at 0.6) for pucks of height h: the
    camera keeps its height above the pucks' tops."""
    c = replace(c, height=c.height - cs.PUCK_H + h)
    return View(name, cs.pixel_rays(c), cs.origin(c), POCKET_C, np.ones((cs.H, cs.W), bool))


def config_view(name: str, config: Config, h: float) -> View:
    """The project's camera of ``config`` (pucks 0.6 tall) for pucks of height h, the
    camera kept at its height above their tops."""
    cal = build_calibration(config)
    geom = RobotGeometry.from_config(config)
    top = cal.camera_height - config.pucks.height
    return View(name, cal.ray, np.array([cal.camera_x, 0.0, top + h]),
                geom.gripper_centre, cal.valid)


def _plane(v: View, z: float) -> np.ndarray:
    d, o = v.ray, v.origin
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(d[..., 2] < 0, (z - o[2]) / d[..., 2], np.nan)
    return np.stack([o[0] + t * d[..., 0], o[1] + t * d[..., 1]], -1)


def _axis_distance(v: View, h: float, x: float) -> np.ndarray:
    """Least horizontal distance of each ray's path between the planes z = h and 0 from
    the vertical through (x, 0) (inf for rays not pointing down)."""
    top, floor = _plane(v, h), _plane(v, 0.0)
    a, d = top - (x, 0.0), floor - top
    t = np.clip(-(a * d).sum(-1) / np.maximum((d * d).sum(-1), 1e-18), 0, 1)
    return np.nan_to_num(np.hypot(*np.moveaxis(a + t[..., None] * d, -1, 0)), nan=np.inf)


def _top_distance(v: View, z: float, x: float) -> np.ndarray:
    p = _plane(v, z)
    return np.nan_to_num(np.hypot(p[..., 0] - x, p[..., 1]), nan=np.inf)


#: candidate holes: name -> what it is
CANDIDATES = {
    "code": "today: the disc of radius 2r - R on the held puck's top about the pocket "
            "centre, inside the pocket volume",
    "puck at back": "the whole image of a puck at the pocket back (centre R - r behind the "
                    "pocket centre), top and side",
    "puck at centre": "the whole image of a puck at the pocket centre",
    "disc at top": "the pocket's disc (radius R) on the plane of the pucks' tops",
    "union": "every pixel some puck in the pocket covers (the pocket volume's image)",
    "intersection": "the pixels every puck in the pocket covers (its path within 2r - R "
                    "of the pocket centre)",
}


def candidate_masks(v: View, h: float) -> dict[str, np.ndarray]:
    cx, rr, big = v.pocket_x, R_PUCK, POCKET_R
    near = _axis_distance(v, h, cx)
    pocket = near <= big
    back = _axis_distance(v, h, cx - (big - rr)) <= rr
    out = {
        "code": (_top_distance(v, h, cx) <= 2 * rr - big) & pocket,
        "puck at back": back,
        "puck at centre": near <= rr,
        "disc at top": _top_distance(v, h, cx) <= big,
        "union": pocket,
        "intersection": near <= 2 * rr - big,
    }
    return {k: m & v.valid for k, m in out.items()}


def best_circle(v: View, real: np.ndarray) -> tuple[float, float, float, float]:
    """(IoU, z, x, radius) of the horizontal circle whose image best fits ``real``: how
    close any disc-shaped hole could come (not a model)."""
    best = (0.0, 0.0, 0.0, 0.0)
    for z in np.arange(0.0, 2.01, 0.25):
        p = _plane(v, z)
        for x in np.arange(-3.0, 1.01, 0.1):
            dist = np.nan_to_num(np.hypot(p[..., 0] - (v.pocket_x + x), p[..., 1]),
                                 nan=np.inf)
            for rad in np.arange(2.4, 4.21, 0.1):
                score = cs.iou((dist <= rad) & v.valid, real)
                if score > best[0]:
                    best = (score, float(z), float(x), float(rad))
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data", type=Path, help="folder of the robots' grid_calib folders")
    ap.add_argument("--out", type=Path, default=Path("docs/fidelity"))
    ap.add_argument("--no-figures", action="store_true")
    args = ap.parse_args()

    print("== 1. puck height (640 x 480 photos) ==")
    cams, pucks = {}, []
    for r in ROBOTS:
        cams[r], rms = top_camera(args.data, r)
        print(f"{r}: fit D to the 640 x 480 clicks, RMS {rms:.2f} px; camera "
              f"{cams[r].height:.2f} cm above the pucks' tops, dx {cams[r].dx:+.2f}")
        pucks += measure_pucks(args.data, r, cams[r])
    used = [p for p in pucks if p.ok]
    for p in pucks:
        h1, h0 = predicted(p, 1.0), predicted(p, 0.6)
        print(f"  {p.robot} puck {p.index:2d} ({p.x:5.2f}, {p.y:6.2f}): band "
              f"{p.bottom - p.rim:5.2f} px (dark {p.floor - p.side_end:.2f}); predicted "
              f"{h0[2] - h0[1]:5.2f} at h 0.6, {h1[2] - h1[1]:5.2f} at h 1.0"
              + ("" if p.ok else f"  -- left out: {p.why}"))
    print(f"  {len(used)} of {len(pucks)} pucks used")
    fits = {}
    for r in (*ROBOTS, "pooled"):
        ps = [p for p in used if r in ("pooled", p.robot)]
        h, sd, rms, res = fit_height(ps)
        lo = fit_height(ps, "side_end")[0]
        hi = fit_height(ps, "floor")[0]
        far = fit_height(ps, rim="far")
        # a robust check: refit without bands more than 3 robust sd (1.4826 MAD) off
        mad = 1.4826 * float(np.median(np.abs(res)))
        kept = [p for p, e in zip(ps, res, strict=True) if abs(e) <= 3 * mad]
        clip = fit_height(kept)
        fits[r] = (h, sd, rms, lo, hi, far[0], far[1], len(ps))
        print(f"{r:>6}: n = {len(ps):2d}  h = {h:.3f} +- {sd:.3f} cm  RMS {rms:.2f} px "
              f"(max {np.abs(res).max():.2f}); bottom edge at the side's end {lo:.3f}, at "
              f"the floor {hi:.3f}; from the far rim {far[0]:.3f} +- {far[1]:.3f} "
              f"(RMS {far[2]:.2f} px); without {len(ps) - len(kept)} outliers "
              f"{clip[0]:.3f} +- {clip[1]:.3f} (RMS {clip[2]:.2f} px)")
        for p, e in zip(ps, res, strict=True):
            if abs(e) > 3 * mad:
                print(f"        outlier: {p.robot} puck {p.index} ({p.x:.2f}, {p.y:.2f}), "
                      f"residual {e:+.2f} px")
    h_meas = round(fits["pooled"][0], 2)
    ps = used
    meas = np.array([p.bottom - p.rim for p in ps])
    for h in (0.6, h_meas):
        pred = np.array([predicted(p, h)[2] - predicted(p, h)[1] for p in ps])
        print(f"  bands at h = {h}: measured / predicted {np.mean(meas / pred):.2f} on "
              f"average, RMS residual {np.sqrt(np.mean((meas - pred) ** 2)):.2f} px")

    print(f"\n== 2. self-view: held puck against the real gripperHole (IoU); puck height "
          f"0.6 and {h_meas} ==")
    hole = {r: cs.load_mask(robot_dir(args.data, r) / "gripperHole_160x120.png")
            for r in ROBOTS}
    grid = {r: cs.load_grid(robot_dir(args.data, r) / "phase1_160x120.csv") for r in ROBOTS}
    data = {r: (p[k], f[k]) for r, (p, f, k) in grid.items()}
    lens = ("f", "k1", "row0", "col0", "pitch", "roll")
    own = {"B": {r: cs.fit({r: data[r]}, (*lens, "height")).cams[r] for r in ROBOTS},
           "D": {r: cs.fit({r: data[r]}, (*lens, "height", "dx", "dy")).cams[r]
                 for r in ROBOTS}}
    paper = Config.paper()
    offset = paper.with_overrides(OFFSET_CAMERA)
    table: dict[tuple[float, str, str], float] = {}
    rows: dict[tuple[float, str, str], tuple[int, int, int]] = {}
    masks_default = {}
    for h in (0.6, h_meas):
        views = {("default", r): config_view("default", paper, h) for r in ROBOTS}
        views.update({("offset camera", r): config_view("offset", offset, h) for r in ROBOTS})
        views.update({(f"own {n}", r): cam_view(n, own[n][r], h) for n in own for r in ROBOTS})
        cache: dict[str, dict[str, np.ndarray]] = {}
        for (cam, r), v in views.items():
            key = cam if cam in ("default", "offset camera") else f"{cam}{r}"
            if key not in cache:
                cache[key] = candidate_masks(v, h)
            for name, m in cache[key].items():
                table[(h, name, f"{cam} {r}")] = cs.iou(m, hole[r])
                rows[(h, name, f"{cam} {r}")] = cs.rows_of(m)
        masks_default = cache["default"]  # the last: pucks h_meas tall
        cols = [f"{c} {r}" for c in ("own B", "own D", "default", "offset camera")
                for r in ROBOTS]
        print(f"-- puck height {h}: columns " + ", ".join(cols))
        for name in CANDIDATES:
            vals = [table[(h, name, c)] for c in cols]
            print(f"  {name:15s} " + " ".join(f"{x:.2f}" for x in vals)
                  + f"   rows (default, 113) {rows[(h, name, 'default 113')][:2]}")
    print("real gripperHole rows: " + ", ".join(f"{r}: {cs.rows_of(hole[r])[:2]}"
                                                  for r in ROBOTS))
    # the project's implementation of the options, against the study's own
    for opt in ("code", "held_puck"):
        cfg = paper.with_overrides({"camera.self_view": opt})
        cal = build_calibration(cfg)
        pocket, in_hole = _pocket(cfg, RobotGeometry.from_config(cfg), cal.ray)
        in_hole &= cal.valid
        first = int(np.flatnonzero((pocket & cal.valid).any(axis=1))[0])
        print(f"camera.self_view = {opt!r}: hole IoU on 113 {cs.iou(in_hole, hole['113']):.2f}"
              f", {int(in_hole.sum())} hole px, {int((cal.visible & pocket).sum())} visible "
              f"pocket px, {int(cal.visible.sum())} visible, {int(cal.has_ground.sum())} with "
              f"ground; gripper rows {int(cal.gripper_rows.sum())} (from row {first}), "
              f"{len(cal.gripper_centre)} carried-colour px, "
              f"{int((cal.bz & ~cal.visible).sum())} BZ px hidden")
    print("real gripperHeight (rows from the first body row): " + ", ".join(
        f"{r}: {120 - rows_of_body(args.data, r)}" for r in ROBOTS))
    print("-- the best-fitting horizontal circle (no model; IoU, z, x from the pocket "
          "centre, radius)")
    for r in ROBOTS:
        for n in ("B", "D"):
            b = best_circle(cam_view(n, own[n][r], 0.6), hole[r])
            print(f"  own {n} {r}: IoU {b[0]:.2f} at z {b[1]:.2f}, x {b[2]:+.1f}, "
                  f"radius {b[3]:.1f}")
    b = best_circle(config_view("default", paper, 0.6), hole["113"])
    print(f"  default 113: IoU {b[0]:.2f} at z {b[1]:.2f}, x {b[2]:+.1f}, radius {b[3]:.1f}"
          f" (the pocket back is at x {-(POCKET_R - R_PUCK):+.2f} for a puck's centre)")

    print(f"\n== 3. what pucks {h_meas} cm tall change (default camera) ==")
    top = paper.camera.mount_height - paper.pucks.height
    for label, ov in (("today", {}),
                      (f"pucks.height {h_meas}, mount_height {top + h_meas:.2f} (the grid fit "
                       "kept)", {"pucks.height": h_meas, "camera.mount_height": top + h_meas}),
                      (f"pucks.height {h_meas} alone", {"pucks.height": h_meas})):
        cam = camera_for(paper.with_overrides(ov))
        th = cam.thresholds
        rng, area = cam.puck_areas
        at = " ".join(f"{d} cm {np.interp(d, rng, area):.1f}" for d in (13, 25, 40))
        print(f"  {label}: tau_match {th.tau_match:.3f}, tau_no_match {th.tau_no_match:.3f};"
              f" a lone puck's blob area (cm^2; footprint {math.pi * R_PUCK ** 2:.1f}): {at}")

    if not args.no_figures:
        args.out.mkdir(parents=True, exist_ok=True)
        figures(args.out, pucks, cams, fits, table, h_meas, masks_default)


def rows_of_body(data: Path, robot: str) -> int:
    return cs.rows_of(cs.load_mask(robot_dir(data, robot) / "gripperBody_160x120.png"))[0]


def figures(out: Path, pucks: list[Puck], cams: dict[str, cs.Cam],
            fits: dict[str, tuple], table: dict, h_meas: float,
            masks: dict[str, np.ndarray]) -> None:
    """selfview_height.png (measured against predicted bands) and selfview_masks.png (the
    candidates under the default camera, and the IoU table): numbers and our renders."""
    fig, ax = plt.subplots(figsize=(5.2, 4.2))
    used = [p for p in pucks if p.ok]
    for h, style in ((0.6, "x"), (fits["pooled"][0], "o")):
        pred = []
        for p in used:
            _, rim, bottom = predicted(p, h)
            pred.append(bottom - rim)
        ax.plot(pred, [p.bottom - p.rim for p in used], style, mfc="none",
                label=f"predicted for h = {h:.2f} cm")
    lim = [0, 24]
    ax.plot(lim, lim, "k-", lw=0.6)
    ax.set_xlim(lim)
    ax.set_ylim(lim)
    ax.set_xlabel("predicted side band, px (640 x 480)")
    ax.set_ylabel("measured side band, px")
    ax.set_title(f"{len(used)} grid pucks of 4 robots", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "selfview_height.png", dpi=80)

    names = list(CANDIDATES)
    fig = plt.figure(figsize=(10.5, 5.6))
    grid = fig.add_gridspec(2, len(names), height_ratios=[1, 1.5])
    for k, name in enumerate(names):
        ax = fig.add_subplot(grid[0, k])
        ax.imshow(masks[name], cmap="Greens", vmin=0, vmax=1.3, interpolation="nearest")
        ax.add_patch(plt.Rectangle((79.5 - 25, 75.5), 50, 15, fill=False, ls="--", lw=0.8))
        ax.set_xlim(29.5, 129.5)
        ax.set_ylim(119.5, 69.5)
        ax.set_title(f"{name}\ndefault camera, 113: "
                     f"{table[(h_meas, name, 'default 113')]:.2f}", fontsize=7)
        ax.set_xticks([30, 80, 129])
        ax.set_yticks([70, 76, 90, 119])
        ax.tick_params(labelsize=6)
    cols = ([f"own B {r}" for r in ROBOTS] + [f"own D {r}" for r in ROBOTS]
            + ["default 113", "offset camera 113"])
    mat = np.array([[table[(h_meas, n, c)] for c in cols] for n in names])
    ax = fig.add_subplot(grid[1, :])
    ax.imshow(mat, cmap="RdYlGn", vmin=0.3, vmax=1.0, aspect="auto")
    for (i, j), val in np.ndenumerate(mat):
        ax.text(j, i, f"{val:.2f}", ha="center", va="center", fontsize=7,
                weight="bold" if val >= 0.8 else "normal")
    ax.set_xticks(range(len(cols)), [c.replace("own ", "own fit ") for c in cols],
                  fontsize=7)
    ax.set_yticks(range(len(names)), names, fontsize=7)
    ax.set_title(f"IoU with the real gripperHole (pucks {h_meas} cm tall; bold: 0.8 or "
                 "more). Top: the candidate holes of the default camera, BZ dashed",
                 fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "selfview_masks.png", dpi=90)


if __name__ == "__main__":
    main()
