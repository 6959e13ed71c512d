"""``pucks.colour_diameter``: pucks coloured only on a disc of their top (the real
air-hockey pucks, docs/fidelity/segment.md), their white rest drawn depth-tested like a
puck and read as floor; the default (None) renders as before."""

from __future__ import annotations

import numpy as np
import pytest

from patchsort.camera import measure as ms
from patchsort.camera.cache import camera_for, camera_key
from patchsort.camera.look import surfaces
from patchsort.camera.render import render_labels
from patchsort.camera.sensor import Sensor
from patchsort.config import Config, ConfigError
from patchsort.labels import FLOOR, PUCK0, PUCK_SIDE, PUCK_WHITE, ROBOT

from .conftest import scene
from .test_render import GOLDEN, GOLDEN_SCENES

BASE = Config.paper()
D = 4.6  # cm, the coloured disc measured off the SRV-1 photos (docs/fidelity/segment.md)


def with_disc(d: float | None = D, **more: object) -> Config:
    return BASE.with_overrides({"pucks.colour_diameter": d, **more})


def one_puck(cfg: Config, x: float, y: float = 0.0, colour: int = 0) -> np.ndarray:
    """The label image (H, W) of an observer at the origin, heading 0, with one puck at
    (x, y) of the robot frame."""
    return render_labels(camera_for(cfg).render_tables, np.zeros((1, 3)), np.array([-1]),
                         np.array([[x, y]]), np.array([colour]), np.zeros((0, 3)))[0]


def puck_geometry(cfg: Config, x: float, y: float) -> tuple[np.ndarray, np.ndarray,
                                                           np.ndarray]:
    """Computed apart from the renderer, per pixel of the camera: (meets the puck, meets
    it on the top within the disc, within 1e-6 cm of the disc's or the puck's rim, where
    either answer is right)."""
    cal = camera_for(cfg).calibration
    ray = cal.ray.astype(float)
    camh, ph = cal.camera_height, cfg.pucks.height
    r, rc = cfg.pucks.radius, cfg.pucks.colour_radius
    cx, cy = x - cal.camera_x, y
    dz = ray[..., 2]
    down = dz < 0
    t = np.where(down, (ph - camh) / np.where(down, dz, -1.0), np.nan)
    top_r = np.hypot(t * ray[..., 0] - cx, t * ray[..., 1] - cy)
    top_r = np.where(down & cal.visible, top_r, np.inf)
    # the side: the ray's horizontal distance to the axis is under r somewhere in 0..ph
    a = ray[..., 0] ** 2 + ray[..., 1] ** 2
    b = ray[..., 0] * cx + ray[..., 1] * cy
    q = cx * cx + cy * cy - r * r
    disc = b * b - a * q
    ts = (b - np.sqrt(np.maximum(disc, 0.0))) / np.where(a > 0, a, 1.0)
    z = ts * dz
    side = (disc >= 0) & (ts > 0) & (z >= -camh) & (z <= ph - camh) & cal.visible
    meets = (top_r <= r) | side
    edge = (np.abs(top_r - rc) < 1e-6) | (np.abs(top_r - r) < 1e-6) | (np.abs(disc) < 1e-9)
    return meets, top_r <= rc, edge


def test_bad_colour_diameters_are_refused() -> None:
    for bad in (0.0, -1.0, 6.4, float("nan"), float("inf")):
        with pytest.raises(ConfigError, match="pucks.colour_diameter") as err:
            with_disc(bad)
        assert "\n" not in str(err.value)
    assert with_disc(6.3).pucks.colour_radius == pytest.approx(3.15)
    assert BASE.pucks.colour_diameter is None and BASE.pucks.colour_radius == 0.0


def test_each_setting_has_its_own_camera() -> None:
    assert len({camera_key(c) for c in (BASE, with_disc(), with_disc(6.3))}) == 3


@pytest.mark.parametrize(("x", "y"), [(14.0, 0.0), (20.0, 3.0), (28.0, -8.0)])
def test_only_the_disc_shows_the_colour_and_the_rest_reads_as_floor(x: float,
                                                                    y: float) -> None:
    """Against the geometry computed apart: a pixel shows the puck's colour exactly where
    its ray meets the top within the disc; the rest of the puck is FLOOR; so is every
    other floor pixel the default render shows the puck on."""
    cfg = with_disc()
    lab = one_puck(cfg, x, y, colour=1)
    meets, disc, edge = puck_geometry(cfg, x, y)
    sure = ~edge
    assert disc.sum() > 10
    assert np.array_equal((lab == PUCK0 + 1)[sure], disc[sure])
    assert (lab[meets & ~disc & sure] == FLOOR).all()
    assert not (lab == PUCK_WHITE).any()
    plain = one_puck(BASE, x, y, colour=1)
    assert np.array_equal(plain[sure] == PUCK0 + 1, meets[sure])
    # the option changes nothing but puck pixels, and those only to FLOOR
    changed = lab != plain
    assert (plain[changed] == PUCK0 + 1).all() and (lab[changed] == FLOOR).all()


def test_the_white_part_hides_what_lies_behind_it() -> None:
    """A puck's white rim and side hide a robot just behind it, as the whole-colour puck
    does (no puck's top can be hidden by another puck: all tops lie in one plane above
    every puck). The pixels where the puck hides the robot read FLOOR, not ROBOT."""
    x = 20.0
    robot = np.array([[x + 3.15 + 0.3 + 5.4, 0.0, np.pi / 2]])  # its hull's face 0.3 behind

    def render(cfg: Config, pucks: np.ndarray, robots: np.ndarray) -> np.ndarray:
        return render_labels(camera_for(cfg).render_tables, np.zeros((1, 3)),
                             np.array([-1]), pucks, np.zeros(len(pucks), dtype=np.int64),
                             robots)[0]

    puck = np.array([[x, 0.0]])
    plain = render(BASE, puck, robot)
    disc = render(with_disc(), puck, robot)
    robot_alone = render(with_disc(), np.zeros((0, 2)), robot) == ROBOT
    covered = plain == PUCK0
    hidden = covered & robot_alone
    assert hidden.sum() > 5  # the puck hides part of the robot
    assert (disc[hidden] == FLOOR).sum() > 5  # some of it by its white part
    assert not (disc[covered] == ROBOT).any()
    assert np.array_equal(disc == ROBOT, plain == ROBOT)
    assert set(np.unique(disc[covered])) <= {FLOOR, PUCK0}


@pytest.mark.parametrize("name", sorted(GOLDEN_SCENES))
def test_the_default_and_the_disc_against_the_goldens(name: str) -> None:
    """None renders the golden bytes; with the disc, a golden scene differs only where the
    golden shows a puck, and there only to FLOOR (the same object is nearest: the white
    part occludes as the puck does); the counts the renderer keeps equal a full scan's."""
    golden = np.load(GOLDEN / f"{name}_160.npy")
    assert np.array_equal(Sensor(with_disc(None)).render(GOLDEN_SCENES[name]), golden)
    sensor = Sensor(with_disc())
    lab = sensor.render(GOLDEN_SCENES[name])
    changed = lab != golden
    assert (golden[changed] >= PUCK0).all() and (lab[changed] == FLOOR).all()
    assert changed.any() and (lab >= PUCK0).any()
    cal = sensor.calibration
    drawn = np.empty((len(lab), ms.N_FIXED + 2 * len(cal.colours)), dtype=np.int64)
    rows = np.empty((len(lab), cal.height, 4), dtype=np.int32)
    tables = sensor.tables
    render_labels(tables, np.column_stack([GOLDEN_SCENES[name].robot_xy,
                                           GOLDEN_SCENES[name].robot_heading]),
                  np.arange(len(lab)), GOLDEN_SCENES[name].puck_xy,
                  GOLDEN_SCENES[name].puck_colour,
                  np.column_stack([GOLDEN_SCENES[name].robot_xy,
                                   GOLDEN_SCENES[name].robot_heading]),
                  counts=drawn, spans=rows)
    scanned, _ = ms.measure_labels(cal, lab)
    fixed = [ms.C_WALL_L, ms.C_WALL_R, ms.C_ROBOT_L, ms.C_ROBOT_R, ms.C_ROBOT, ms.C_ACTIVE]
    assert np.array_equal(drawn[:, fixed], scanned[:, fixed])
    assert np.array_equal(drawn[:, ms.N_FIXED:], scanned[:, ms.N_FIXED:])


def test_lone_puck_areas_shrink_by_the_discs_area() -> None:
    """The lone-puck blob areas by range (``camera.puck_area``): the disc's over the whole
    top's (d = D: coloured top, white side) is (4.6 / 6.3)^2 = 0.533, as both are discs of
    the top plane whose ground areas scale alike. Each range's area is the mean of 9
    bearings' blobs of 20-150 px at 160 x 120, whose edge pixels are cut either way, so
    each ratio is allowed 8 %, their median 3 %. And the whole-colour puck's area is larger
    still: its side shows too."""
    ranges, disc = camera_for(with_disc()).puck_areas
    _, top = camera_for(with_disc(6.3)).puck_areas
    _, whole = camera_for(BASE).puck_areas
    near = (ranges >= 10.0) & (ranges <= 25.0)
    ratio = disc[near] / top[near]
    expect = (D / 6.3) ** 2
    assert np.median(ratio) == pytest.approx(expect, rel=0.03)
    assert np.all(np.abs(ratio / expect - 1) < 0.08), ratio.round(3)
    assert np.all(whole[near] > top[near])


@pytest.fixture(scope="module")
def disc_thresholds() -> tuple[Config, object]:
    cfg = with_disc()
    return cfg, camera_for(cfg).thresholds


def test_bz_proportions_and_tau_match_follow_the_disc(
        disc_thresholds: tuple[Config, object]) -> None:
    """tau_match is derived from the disc's colour: one puck wholly in BZ exceeds it
    (rendered through the sensor, whose BZ proportions equal the derivation's), and its
    BZ proportion is smaller than the whole-colour puck's at the same place."""
    cfg, t = disc_thresholds
    sensor, plain = Sensor(cfg), Sensor(BASE)
    tau = t.tau_match  # type: ignore[attr-defined]
    assert tau < t.p1_inside < camera_for(BASE).thresholds.p1_inside  # type: ignore[attr-defined]
    single = t.single_inside[:: max(1, len(t.single_inside) // 25)]  # type: ignore[attr-defined]
    lows = []
    for x, y in single:
        bz = sensor.sense(scene([(x, y, 0)]))[0].bz[0]
        assert bz > tau
        assert bz < plain.sense(scene([(x, y, 0)]))[0].bz[0]
        lows.append(bz)
    assert min(lows) >= t.p1_inside - 1e-12  # type: ignore[attr-defined]


def test_the_photo_view_shows_the_white_part() -> None:
    """``camera.look``: the disc keeps its colour; the rest of the puck, FLOOR in the label
    image, is PUCK_SIDE (white); the floor off the puck stays floor."""
    cfg = with_disc()
    x, y = 16.0, 1.0
    lab = one_puck(cfg, x, y, colour=2)
    cam = camera_for(cfg)
    surf = surfaces(cam.render_tables, cam.masked_surfaces, lab, np.zeros((1, 3)),
                    np.array([[x, y]]), np.array([2]))
    meets, disc, edge = puck_geometry(cfg, x, y)
    sure = ~edge
    assert np.array_equal((surf == PUCK0 + 2)[sure], disc[sure])
    assert np.array_equal((surf == PUCK_SIDE)[sure], (meets & ~disc)[sure])
    assert ((surf == FLOOR) == (lab == FLOOR) & ~(surf == PUCK_SIDE)).all()
