"""The camera panel: the selected robot's photo-like view (or its label image's colour view),
magnified, under its overlays."""

from __future__ import annotations

import numpy as np
import pytest

from patchsort import Config, Simulation
from patchsort import labels as lab
from patchsort.camera.cache import camera_for
from patchsort.camera.look import robot_poses, surfaces
from patchsort.draw.frame import LastSight, ViewOptions, render_frame
from patchsort.draw.palette import (
    FLOOR_RGB,
    MASKED_RGB,
    ROBOT_RGB,
    WALL_RGB,
    photo_palette,
    puck_rgb,
)
from patchsort.world.state import WorldState

SEEKER = Config.paper().with_overrides({"controller.name": "seeker", "robots.count": 3})


def scaled_up(labels: np.ndarray, colours: tuple[str, ...], m: int) -> np.ndarray:
    """The oracle: every label pixel an m x m square of the SPEC's colour for its label."""
    table = {lab.FLOOR: FLOOR_RGB, lab.WALL: WALL_RGB, lab.ROBOT: ROBOT_RGB,
             lab.MASKED: MASKED_RGB}
    table.update({lab.puck_label(k): puck_rgb(c, k) for k, c in enumerate(colours)})
    rgb = np.zeros((*labels.shape, 3), dtype=np.uint8)
    for code, colour in table.items():
        rgb[labels == code] = colour
    return np.kron(rgb, np.ones((m, m, 1), dtype=np.uint8))


def photo_scaled_up(labels: np.ndarray, state: WorldState, robot: int, m: int) -> np.ndarray:
    """The photo-like oracle: robot ``robot``'s label image of ``state`` as its surface
    image in the photo palette (``camera.look``, tested in tests/camera/test_look.py),
    every pixel an m x m square."""
    cam = camera_for(SEEKER)
    srf = surfaces(cam.render_tables, cam.masked_surfaces, labels,
                   robot_poses(state, [robot])[0], state.puck_xy, state.puck_colour)
    rgb = photo_palette(state.colours)[srf]
    return np.kron(rgb, np.ones((m, m, 1), dtype=np.uint8))


@pytest.fixture(scope="module")
def sim() -> Simulation:
    s = Simulation(SEEKER, seed=8)
    s.step(30)
    return s


def _panel(sim: Simulation, selected: int, opt: ViewOptions) -> tuple[np.ndarray, np.ndarray]:
    frame = render_frame(sim, selected, opt)
    assert frame.layout.camera_origin is not None
    x, y = frame.layout.camera_origin
    w, h = frame.layout.camera_size
    labels = sim.sensor.labels[selected].copy()
    return frame.rgb[y:y + h, x:x + w], labels


@pytest.mark.parametrize("selected, magnify", [(0, 3), (2, 2)])
def test_bare_panel_equals_the_photo_view_scaled_up(sim: Simulation, selected: int,
                                                    magnify: int) -> None:
    opt = ViewOptions(scale=2, magnify=magnify, overlays=False)
    panel, labels = _panel(sim, selected, opt)
    assert np.array_equal(panel, photo_scaled_up(labels, sim.state(), selected, magnify))


@pytest.mark.parametrize("selected, magnify", [(0, 3), (2, 2)])
def test_bare_plain_panel_equals_the_label_image_scaled_up(sim: Simulation, selected: int,
                                                           magnify: int) -> None:
    opt = ViewOptions(scale=2, magnify=magnify, overlays=False, photo=False)
    panel, labels = _panel(sim, selected, opt)
    assert np.array_equal(panel, scaled_up(labels, sim.state().colours, magnify))


def test_panel_shows_the_current_state(sim: Simulation) -> None:
    _, labels = _panel(sim, 1, ViewOptions(scale=2, magnify=2, overlays=False))
    fresh = sim.sensor.render(sim.state())[1]
    assert np.array_equal(labels, fresh)
    assert len(np.unique(labels)) >= 3  # a real view: floor, wall or pucks, masked corners


def test_with_last_sight_the_panel_is_the_frame_the_robot_decided_on() -> None:
    s = Simulation(SEEKER, seed=8)
    sight = LastSight().attach(s)
    s.step(25)
    frame = render_frame(s, 1, ViewOptions(scale=2, magnify=2, overlays=False), sight=sight)
    assert frame.layout.camera_origin is not None
    x, y = frame.layout.camera_origin
    w, h = frame.layout.camera_size
    sensed = sight.sensed_state(s)
    assert sensed is not None and sensed.step == 24
    seen = s.sensor.render(sensed)[1].copy()
    # the photo view of that frame is of the state sensed: its pucks' sides where they were
    assert np.array_equal(frame.rgb[y:y + h, x:x + w], photo_scaled_up(seen, sensed, 1, 2))


def test_with_last_sight_a_robot_replaying_a_cycle_is_shown_what_it_would_have_seen(
) -> None:
    """A blind robot's frame is skipped by the step; the panel renders it from the state
    the others sensed, not the stale frame it last looked at."""
    s = Simulation(SEEKER.with_overrides({"robots.count": 5}), seed=8)
    sight = LastSight().attach(s)
    blind = None
    for _ in range(400):
        s.step(1)
        step, robots = s.last_frames
        skipped = [r for r in range(5) if r not in robots]
        if step == s.steps_done - 1 and skipped:
            blind = skipped[0]
            break
    assert blind is not None, "some robot should replay a cycle within 400 steps"
    frame = render_frame(s, blind, ViewOptions(scale=2, magnify=2, overlays=False),
                         sight=sight)
    assert frame.layout.camera_origin is not None
    x, y = frame.layout.camera_origin
    w, h = frame.layout.camera_size
    sensed = sight.sensed_state(s)
    assert sensed is not None
    seen = Simulation(SEEKER.with_overrides({"robots.count": 5}), seed=8).sensor.render(
        sensed)[blind].copy()
    assert np.array_equal(frame.rgb[y:y + h, x:x + w], photo_scaled_up(seen, sensed, blind, 2))


def test_panel_with_overlays_matches_the_photo_view_away_from_them(sim: Simulation) -> None:
    m = 4
    panel, labels = _panel(sim, 0, ViewOptions(scale=2, magnify=m))
    oracle = photo_scaled_up(labels, sim.state(), 0, m)
    same = (panel == oracle).all(axis=-1)
    # overlays cover zones, blobs and the target: most of the view is untouched
    assert same.mean() > 0.5
    # the masked corners outside the image circle carry no overlay
    assert same[:m * 4, :m * 4].all() and same[-m * 4:, -m * 4:].all()


def test_drawing_with_the_camera_does_not_change_the_trial() -> None:
    a, b, c = (Simulation(SEEKER, seed=5) for _ in range(3))
    sight = LastSight().attach(c)
    for _ in range(4):
        for s in (a, b, c):
            s.step(3)
        render_frame(b, 1, ViewOptions(scale=1, magnify=1))
        render_frame(c, 1, ViewOptions(scale=1, magnify=1), sight=sight)
    assert np.array_equal(a.state().robot_xy, c.state().robot_xy)
    assert np.array_equal(a.state().robot_xy, b.state().robot_xy)
    assert a.behaviours() == b.behaviours()
