"""Colour segmentation (``camera.segment``): renders round-trip through RGB, the fit, masks."""

from __future__ import annotations

import numpy as np
import pytest

from patchsort import Config, Simulation
from patchsort.camera.cache import camera_for, camera_key
from patchsort.camera.look import robot_poses, surfaces
from patchsort.camera.segment import (
    UNLABELLED,
    ColourModel,
    classify,
    fit_colour_model,
    segment,
    srgb_to_lab,
    with_masks,
)
from patchsort.camera.sensor import Sensor, percept_dict
from patchsort.config import ConfigError
from patchsort.draw.palette import label_palette, palette_colour_model, photo_palette
from patchsort.labels import FLOOR, MASKED, PUCK0, PUCK_SIDE, ROBOT, WALL


@pytest.fixture(scope="module")
def frames() -> tuple[Config, np.ndarray]:
    """Three robots' label images after 200 steps of a seeded paper trial (two laden)."""
    sim = Simulation(Config.paper(), seed=3)
    sim.step(200)
    labels = sim.sensor.labels.copy()
    assert [p.carrying for p in sim.percepts()] == [None, 0, 0]
    return sim.config, labels


def colour_view(config: Config, labels: np.ndarray) -> np.ndarray:
    """The render's colour view (the SPEC's palette, as draw/ colours frames)."""
    return label_palette(config.pucks.colours)[labels]


def test_lab_of_reference_colours() -> None:
    lab = srgb_to_lab(np.array([[255, 255, 255], [0, 0, 0], [255, 0, 0], [0, 255, 0],
                                [0, 0, 255], [128, 128, 128]], dtype=np.uint8))
    want = [[100, 0, 0], [0, 0, 0], [53.24, 80.09, 67.20], [87.73, -86.18, 83.18],
            [32.30, 79.19, -107.86], [53.59, 0, 0]]  # CIELAB D65 of sRGB (standard tables)
    assert np.allclose(lab, want, atol=0.02)
    with pytest.raises(ValueError):
        srgb_to_lab(np.zeros((2, 3)))


def test_fit_then_segment_gives_back_the_render(frames: tuple[Config, np.ndarray]) -> None:
    config, labels = frames
    cal = camera_for(config).calibration
    rgb = colour_view(config, labels)
    model, report = fit_colour_model(list(zip(rgb, labels, strict=True)))
    # one centroid per class the frames show (masked pixels are the calibration's)
    assert sorted(model.codes.tolist()) == [FLOOR, WALL, ROBOT, PUCK0, PUCK0 + 1, PUCK0 + 2]
    assert report.scores.max() == 1.0 and np.all(report.spread < 1e-3)
    for k in range(len(labels)):
        assert np.array_equal(segment(rgb[k], model, cal), labels[k])
    # the config section round-trips to a model that segments alike
    again = ColourModel.from_config(model.to_config(config.pucks.colours), config.pucks.colours)
    assert np.array_equal(segment(rgb[1], again, cal), labels[1])
    # and the palette's own model (what perceive uses without one) does too
    palette = palette_colour_model(config.pucks.colours)
    assert all(np.array_equal(segment(rgb[k], palette, cal), labels[k]) for k in range(3))


def test_segmented_frames_give_the_renders_percepts(frames: tuple[Config, np.ndarray]) -> None:
    config, labels = frames
    sensor = Sensor(config)
    rgb = colour_view(config, labels)
    model, _ = fit_colour_model(list(zip(rgb, labels, strict=True)))
    seg = np.stack([segment(x, model, sensor.calibration) for x in rgb])
    colours = config.pucks.colours
    got = [percept_dict(p, colours) for p in sensor.percepts(seg)]
    want = [percept_dict(p, colours) for p in sensor.percepts(labels)]
    assert got == want
    assert [g["carrying"] for g in got] == [None, "red", "red"] and got[0]["blobs"]


def test_the_measured_tolerance_carries_noisy_pixels(frames: tuple[Config, np.ndarray]) -> None:
    """Pixels a little off their class's colour (sensor noise, sigma 6 of 255 per channel)
    still find it: the fit's tolerance covers 95 % of each class's example pixels."""
    config, labels = frames
    cal = camera_for(config).calibration
    rng = np.random.default_rng(0)
    rgb = colour_view(config, labels).astype(float)
    noisy = np.clip(rgb + rng.normal(0, 6, rgb.shape), 0, 255).astype(np.uint8)
    model, report = fit_colour_model(list(zip(noisy[:2], labels[:2], strict=True)))
    assert report.knee <= model.tolerance
    seg = segment(noisy[2], model, cal)  # a frame the fit did not see
    assert (seg == labels[2]).mean() > 0.99
    # a colour far from every class falls back to the floor
    blue_sky = srgb_to_lab(np.array([[[0, 255, 255]]], dtype=np.uint8))
    assert classify(blue_sky, model)[0, 0] == FLOOR


def photo_scenes(config: Config, scenes: list[tuple[int, int]]
                 ) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """(photo-like render, label image, puck-side pixels) of every robot of trials of
    ``scenes`` (seed, steps), each frame of the state it is rendered from."""
    cam = camera_for(config)
    palette = photo_palette(config.pucks.colours)
    out = []
    for seed, steps in scenes:
        sim = Simulation(config, seed=seed)
        sim.step(steps)
        state = sim.state()
        labels = sim.sensor.render(state).copy()
        srf = surfaces(cam.render_tables, cam.masked_surfaces, labels,
                       robot_poses(state, list(range(len(labels)))), state.puck_xy,
                       state.puck_colour)
        out += [(palette[s], lab, s == PUCK_SIDE) for s, lab in zip(srf, labels, strict=True)]
    return out


def test_a_model_fitted_on_photo_renders_reads_other_scenes_back() -> None:
    """The round trip of the photo-like view (issue 22, part 3): a colour model fitted on
    our photo-like renders of some scenes gives back the label image of other scenes'
    renders on every pixel but the pucks' sides, and reads every side pixel as floor.

    A puck's side is white on the photo, as on the real pucks, and a puck in the label
    image (the renderer's perfect segmentation, which the trials read): so the fit's
    examples leave side pixels unlabelled (snapshot's ``photo_<i>.npy``), and the colour
    model, like any on a real photo, reads them as no puck. Counted as their puck's, they
    would pull each puck class toward white (the fit's tolerance: from 1 to 64 Delta E).
    """
    config = Config.paper()
    cal = camera_for(config).calibration
    train = photo_scenes(config, [(3, 200), (5, 60)])
    test = photo_scenes(config, [(8, 400), (11, 150)])

    def unlabelled_sides(frames: list[tuple[np.ndarray, np.ndarray, np.ndarray]]
                         ) -> list[tuple[np.ndarray, np.ndarray]]:
        return [(rgb, np.where(side, UNLABELLED, lab).astype(np.uint8))
                for rgb, lab, side in frames]

    model, _ = fit_colour_model(unlabelled_sides(train))
    assert sorted(model.codes.tolist()) == [FLOOR, WALL, ROBOT, PUCK0, PUCK0 + 1, PUCK0 + 2]
    sides = 0
    for rgb, lab, side in test:
        seg = segment(rgb, model, cal)
        assert np.array_equal(seg[~side], lab[~side])
        assert np.all(seg[side] == FLOOR)
        sides += int(side.sum())
    assert sides > 100 and sum(int((lab >= PUCK0).sum()) for _, lab, _ in test) > 4 * sides
    polluted, _ = fit_colour_model([(rgb, lab) for rgb, lab, _ in train])
    assert model.tolerance < 5 and polluted.tolerance > 30
    # with sensor noise (sigma 6 of 255 per channel) nearly every pixel still reads back
    rng = np.random.default_rng(0)

    def noisy(frames: list[tuple[np.ndarray, np.ndarray, np.ndarray]]
              ) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        return [(np.clip(rgb + rng.normal(0, 6, rgb.shape), 0, 255).astype(np.uint8), lab,
                 side) for rgb, lab, side in frames]

    model, _ = fit_colour_model(unlabelled_sides(noisy(train)))
    for rgb, lab, side in noisy(test):
        seg = segment(rgb, model, cal)
        assert (seg[~side] == lab[~side]).mean() > 0.99
        assert (seg[side] < PUCK0).mean() > 0.99


def test_real_gripper_masks_replace_ours(frames: tuple[Config, np.ndarray]) -> None:
    config, labels = frames
    cal = camera_for(config).calibration
    body = np.zeros(cal.shape, dtype=bool)
    hole = np.zeros(cal.shape, dtype=bool)
    body[100:, 40:120] = True
    hole[108:116, 70:90] = True
    masked = with_masks(cal, body, hole)
    rgb = colour_view(config, labels[0])  # the unladen robot's frame
    rgb[hole] = label_palette(config.pucks.colours)[PUCK0 + 1]  # a green puck in the hole
    seg = segment(rgb, palette_colour_model(config.pucks.colours), masked)
    assert np.all(seg[body & ~hole] == MASKED)
    assert np.all(seg[hole] == PUCK0 + 1)  # visible and on the floor though our pocket hid it
    assert np.flatnonzero(masked.gripper_rows)[0] == 100
    assert sorted(masked.gripper_centre.tolist()) == np.flatnonzero(hole).tolist()
    p = Sensor(config, calibration=masked).percepts(seg[None])[0]
    assert p.carrying == 1
    assert all(b.row < 100 for b in p.blobs)  # a laden robot's blobs stop at its gripper rows
    with pytest.raises(ValueError, match="mask is"):
        with_masks(cal, body[:-1])
    # our own body mask given as the real one gives back our calibration's pixels
    ours = with_masks(cal, cal.valid & ~cal.visible)
    assert np.array_equal(ours.visible, cal.visible)
    assert np.array_equal(ours.has_ground, cal.has_ground)
    assert np.array_equal(ours.ground_area, cal.ground_area)
    assert np.array_equal(ours.ground, cal.ground, equal_nan=True)
    assert (~cal.has_ground & masked.has_ground).any()  # what our model hid is floor now


def test_fit_refuses_examples_without_labels() -> None:
    rgb = np.zeros((4, 4, 3), dtype=np.uint8)
    with pytest.raises(ValueError, match="no labelled pixels"):
        fit_colour_model([(rgb, np.full((4, 4), UNLABELLED, dtype=np.uint8))])
    with pytest.raises(ValueError, match="differ"):
        fit_colour_model([(rgb, np.zeros((3, 4), dtype=np.uint8))])


def test_colour_model_config_is_checked_and_keeps_the_camera() -> None:
    base = Config.paper()
    section = {"centroids": {"floor": [90.0, 0.0, 0.0], "red": [50.0, 60.0, 40.0]},
               "tolerance": 20.0}
    with_model = base.with_overrides({"camera.colour_model": section})
    assert camera_key(with_model) == camera_key(base)  # no table of the camera changes
    assert Config.from_toml(with_model.to_toml()) == with_model
    bad = {**section, "centroids": {"blue": [30.0, 10.0, -60.0]}}
    with pytest.raises(ConfigError, match="camera.colour_model.centroids: 'blue'"):
        base.with_overrides({"camera.colour_model": bad})
    with pytest.raises(ConfigError, match="tolerance"):
        base.with_overrides({"camera.colour_model": {**section, "tolerance": 0}})
