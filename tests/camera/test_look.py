"""The surface image and the photo-like view (``camera.look``, ``draw.palette``): a puck's
top in its colour over its white side, the own gripper's blue body, the label image
untouched."""

from __future__ import annotations

import numpy as np
import pytest

from patchsort import Config, Simulation
from patchsort.camera.cache import camera_for
from patchsort.camera.look import photos, robot_poses, surfaces
from patchsort.camera.render import render_labels
from patchsort.draw.camera import photo_view
from patchsort.draw.palette import (
    CREAM_RGB,
    GRIPPER_RGB,
    OUTSIDE_RGB,
    PUCK_SIDE_RGB,
    RIM_RGB,
    ROBOT_RGB,
    ROOM_RGB,
    photo_palette,
    puck_rgb,
)
from patchsort.labels import FLOOR, MASKED, OUTSIDE, OWN_BODY, PUCK0, PUCK_SIDE, ROBOT, WALL
from patchsort.world.state import WorldState

CONFIG = Config.paper()


@pytest.fixture(scope="module")
def scenes() -> list[tuple[WorldState, np.ndarray]]:
    """(state, every robot's label image of it) of three seeded paper trials."""
    out = []
    for seed, steps in ((3, 200), (5, 60), (8, 400)):
        sim = Simulation(CONFIG, seed=seed)
        sim.step(steps)
        state = sim.state()
        out.append((state, sim.sensor.render(state).copy()))
    return out


def surface_of(state: WorldState, labels: np.ndarray) -> np.ndarray:
    cam = camera_for(CONFIG)
    return surfaces(cam.render_tables, cam.masked_surfaces, labels,
                    robot_poses(state, list(range(len(labels)))), state.puck_xy,
                    state.puck_colour)


def tops_oracle(state: WorldState, robot: int) -> tuple[np.ndarray, np.ndarray]:
    """(top, near the rim) per pixel of robot ``robot``'s camera, in world coordinates: the
    ray's point on the pucks' top plane lies within a puck's radius of its centre (any
    puck), or within 1e-6 cm of the radius (either answer is right there)."""
    cal = camera_for(CONFIG).calibration
    ray = cal.ray
    camh, ph, r = cal.camera_height, CONFIG.pucks.height, CONFIG.pucks.radius
    down = ray[..., 2] < 0
    t = np.where(down, (ph - camh) / np.where(down, ray[..., 2], -1.0), np.nan)
    x, y = cal.camera_x + t * ray[..., 0], t * ray[..., 1]  # robot frame
    (ox, oy), h = state.robot_xy[robot], state.robot_heading[robot]
    wx = ox + np.cos(h) * x - np.sin(h) * y
    wy = oy + np.sin(h) * x + np.cos(h) * y
    d = np.hypot(wx[..., None] - state.puck_xy[:, 0], wy[..., None] - state.puck_xy[:, 1])
    nearest = np.nan_to_num(d.min(axis=-1), nan=np.inf)
    return nearest < r, np.abs(nearest - r) < 1e-6


def test_the_surface_image_is_the_label_image_but_puck_sides_and_masks(
        scenes: list[tuple[WorldState, np.ndarray]]) -> None:
    """Against the geometry computed apart (world coordinates, every puck): a puck pixel
    keeps its label where its ray meets a puck's top, and is PUCK_SIDE elsewhere; masked
    pixels are outside the image circle, the own body (hidden, looking down) or the room;
    every other pixel is its label."""
    cal = camera_for(CONFIG).calibration
    down = cal.ray[..., 2] < 0
    masked_as = np.where(~cal.valid, OUTSIDE, np.where(~cal.visible & down, OWN_BODY, MASKED))
    n_top = n_side = 0
    for state, labels in scenes:
        before = labels.copy()
        surface = surface_of(state, labels)
        assert np.array_equal(labels, before)  # the labels are only read
        for i in range(len(labels)):
            lab, srf = labels[i], surface[i]
            puck = lab >= PUCK0
            top, rim = tops_oracle(state, i)
            sure = puck & ~rim
            assert np.array_equal(srf[sure], np.where(top, lab, PUCK_SIDE)[sure])
            assert np.all((srf[puck] == lab[puck]) | (srf[puck] == PUCK_SIDE))
            m = lab == MASKED
            assert np.array_equal(srf[m], masked_as[m])
            rest = ~puck & ~m
            assert np.array_equal(srf[rest], lab[rest])
            n_top += int((sure & top).sum())
            n_side += int((sure & ~top).sum())
    assert n_top > 2000 and n_side > 500  # both kinds were checked, many times


def test_a_pucks_side_is_a_crescent_below_its_top() -> None:
    """One puck 12 cm straight ahead: its top is the label's colour, its near side (lower
    in the image, nearer the camera) white, a thin crescent: in every column the side
    pixels lie below the top pixels, and they are a minority of the puck's pixels."""
    cam = camera_for(CONFIG)
    geom_x = cam.calibration.camera_x
    pose = np.array([[0.0, 0.0, 0.0]])
    puck = np.array([[geom_x + 12.0, 0.0]])
    labels = render_labels(cam.render_tables, pose, np.array([-1]), puck, np.array([1]),
                           np.zeros((0, 3)))
    srf = surfaces(cam.render_tables, cam.masked_surfaces, labels, pose, puck, np.array([1]))
    top, side = srf[0] == PUCK0 + 1, srf[0] == PUCK_SIDE
    assert np.array_equal(top | side, labels[0] == PUCK0 + 1)
    assert side.sum() > 20 and top.sum() > 4 * side.sum()
    for col in np.flatnonzero(side.any(axis=0)):
        rows_top = np.flatnonzero(top[:, col])
        if rows_top.size:
            assert np.flatnonzero(side[:, col]).min() > rows_top.max()


def test_the_photo_view_colours(scenes: list[tuple[WorldState, np.ndarray]]) -> None:
    """Puck tops in their colours, sides white, the own gripper's body (the masked own-body
    pixels) blue, floor cream, wall the rim's black, robots blue, the room grey, black
    outside the image circle; the same pass as the surface image and ``photo_view``."""
    cam = camera_for(CONFIG)
    colours = CONFIG.pucks.colours
    pal = photo_palette(colours)
    state, labels = scenes[0]
    srf = surface_of(state, labels)
    rgb = photos(cam.render_tables, cam.masked_surfaces, pal, labels,
                 robot_poses(state, [0, 1, 2]), state.puck_xy, state.puck_colour)
    assert rgb.shape == (*labels.shape, 3) and rgb.dtype == np.uint8
    assert np.array_equal(rgb, pal[srf])
    assert np.array_equal(rgb, photo_view(cam, labels, state, [0, 1, 2]))
    assert np.array_equal(rgb[1], photo_view(cam, labels[1], state, [1]))  # one frame
    want = {FLOOR: CREAM_RGB, WALL: RIM_RGB, ROBOT: ROBOT_RGB, MASKED: ROOM_RGB,
            PUCK_SIDE: PUCK_SIDE_RGB, OWN_BODY: GRIPPER_RGB, OUTSIDE: OUTSIDE_RGB,
            **{PUCK0 + k: puck_rgb(c, k) for k, c in enumerate(colours)}}
    for code, colour in want.items():
        assert (srf == code).any(), code  # every kind of pixel is in these frames
        assert np.all(rgb[srf == code] == colour), code
    cal = cam.calibration
    body = cal.valid & ~cal.visible & (cal.ray[..., 2] < 0)
    blue = (rgb == GRIPPER_RGB).all(axis=-1)
    assert blue[:, body].all() and not blue[:, ~body].any()
    assert PUCK_SIDE_RGB != CREAM_RGB and min(PUCK_SIDE_RGB) > 240  # white, not the table


def test_bad_inputs() -> None:
    cam = camera_for(CONFIG)
    pal = photo_palette(CONFIG.pucks.colours)
    args = (np.zeros((1, 3)), np.zeros((0, 2)), np.zeros(0, dtype=np.int64))
    with pytest.raises(ValueError, match="the camera 160 x 120"):
        surfaces(cam.render_tables, cam.masked_surfaces, np.zeros((60, 80), np.uint8), *args)
    with pytest.raises(ValueError, match="2 label frames but 1 poses"):
        surfaces(cam.render_tables, cam.masked_surfaces, np.zeros((2, 120, 160), np.uint8),
                 *args)
    with pytest.raises(ValueError, match="palette"):
        photos(cam.render_tables, cam.masked_surfaces, pal[:4], np.zeros((120, 160), np.uint8),
               *args)
