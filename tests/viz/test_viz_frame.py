"""The composed frame: pucks and robots where the world has them, layout, status line."""

from __future__ import annotations

import math

import numpy as np
import pytest

from patchsort import Config, Simulation
from patchsort.control.wander import Wander
from patchsort.draw.frame import LastSight, ViewOptions, render_frame, seek_targets, status_text
from patchsort.draw.palette import BEHAVIOUR_RGB, ROBOT_RGB, puck_rgb
from patchsort.percept import Blob
from patchsort.world.bodies import RobotGeometry

WANDER = Config.paper().with_overrides({"controller.name": "wander", "robots.count": 3})
BARE = ViewOptions(camera=False, overlays=False)


@pytest.fixture(scope="module")
def sim() -> Simulation:
    s = Simulation(WANDER, seed=11)
    s.step(40)
    return s


def _free_pucks(sim: Simulation) -> list[int]:
    """Pucks no robot covers (robots are drawn over pucks)."""
    st = sim.state()
    reach = RobotGeometry.from_config(sim.config).extent + sim.config.pucks.radius + 1
    d = np.hypot(*(st.puck_xy[:, None, :] - st.robot_xy[None, :, :]).transpose(2, 0, 1))
    return [i for i in range(st.n_pucks) if d[i].min() > reach]


@pytest.mark.parametrize("scale", [2.0, 4.0])
def test_each_puck_shows_its_colour_at_its_position(sim: Simulation, scale: float) -> None:
    frame = render_frame(sim, options=ViewOptions(scale=scale, camera=False))
    st = sim.state()
    free = _free_pucks(sim)
    assert len(free) >= 20
    for i in free:
        col, row = frame.layout.table_px(*st.puck_xy[i])
        k = int(st.puck_colour[i])
        expected = puck_rgb(st.colours[k], k)
        assert tuple(frame.rgb[int(round(row)), int(round(col))]) == expected, i


def test_each_robot_body_is_drawn_at_its_pose_in_its_behaviour_tint(sim: Simulation) -> None:
    frame = render_frame(sim, options=BARE)
    st = sim.state()
    geom = RobotGeometry.from_config(sim.config)
    x0, y0, x1, _ = geom.hull
    tints = [BEHAVIOUR_RGB.get(b, ROBOT_RGB) for b in sim.behaviours()]
    for i, ((x, y), h) in enumerate(zip(st.robot_xy, st.robot_heading, strict=True)):
        # a point in the rear half of the hull, off the centre line (away from the heading
        # line and the robot's number)
        u, v = x0 + 0.2 * (x1 - x0), 0.45 * y0
        px = x + math.cos(h) * u - math.sin(h) * v
        py = y + math.sin(h) * u + math.cos(h) * v
        col, row = frame.layout.table_px(px, py)
        assert tuple(frame.rgb[int(round(row)), int(round(col))]) == tints[i]
        # just behind the hull is no longer the robot
        u = x0 - 1.5
        col, row = frame.layout.table_px(x + math.cos(h) * u, y + math.sin(h) * u)
        assert tuple(frame.rgb[int(round(row)), int(round(col))]) != tints[i]


def test_frame_sides_are_even_and_the_panel_sits_right_of_the_table(sim: Simulation) -> None:
    frame = render_frame(sim, options=ViewOptions(scale=3.0, magnify=3))
    h, w = frame.rgb.shape[:2]
    assert (w, h) == frame.layout.size and w % 2 == 0 and h % 2 == 0
    cam = frame.layout.camera_origin
    assert cam is not None and cam[0] > frame.layout.table_origin[0] + frame.layout.table.size[0]
    assert frame.layout.camera_size == (160 * 3, 120 * 3)


def test_table_point_inverts_table_px(sim: Simulation) -> None:
    layout = render_frame(sim, options=BARE).layout
    for x, y in [(0.0, 0.0), (50.0, -30.0), (-80.0, 40.0)]:
        assert np.allclose(layout.table_point(*layout.table_px(x, y)), (x, y))


def test_status_line_reports_simulated_time_and_completion(sim: Simulation) -> None:
    text = status_text(sim, 0, steps_per_second=123.0, note="PAUSED")
    seconds = 40 * 3 / 14
    assert "step 40" in text and f"t {seconds:.1f} s" in text
    assert "completion" in text and "clusters" in text and "123 steps/s" in text
    assert text.endswith("PAUSED")
    frame = render_frame(sim, options=ViewOptions(camera=False))
    assert frame.layout.status_origin is not None
    strip = frame.rgb[frame.layout.status_origin[1]:]
    assert (strip == (230, 230, 230)).all(axis=-1).any()  # some text was drawn


class Aiming(Wander):
    """A wanderer that reports a fixed target (views draw the controller's ``target``)."""

    def __init__(self, config: Config, rng: np.random.Generator, blob: Blob) -> None:
        super().__init__(config, rng)
        self._blob = blob

    @property
    def target(self) -> Blob | None:
        return self._blob


@pytest.mark.parametrize("bearing, distance", [(0.0, 30.0), (math.pi / 2, 20.0),
                                               (-0.6, 45.0)])
def test_seek_target_lies_at_the_blobs_bearing_and_camera_distance(bearing: float,
                                                                   distance: float) -> None:
    """Vision's convention: bearing atan2(y, x) in the robot frame (origin at the body
    centre), distance from the camera (``camera_x``, 2.52 behind the hull's front edge)."""
    s = Simulation(WANDER, seed=3)
    st = s.state()
    cam = RobotGeometry.from_config(WANDER).camera_x
    blob = Blob(colour=0, pixels=10, area=5.0, row=70.0, col=80.0, bearing=bearing,
                distance=distance, near_robot=False, touches_gripper=False)
    s.controllers[1] = Aiming(WANDER, np.random.default_rng(0), blob)
    targets = seek_targets(s)
    assert targets[0] is None and targets[2] is None and targets[1] is not None
    x, y = st.robot_xy[1]
    h = st.robot_heading[1]
    dx, dy = targets[1][0] - x, targets[1][1] - y
    u, v = math.cos(h) * dx + math.sin(h) * dy, -math.sin(h) * dx + math.cos(h) * dy
    assert math.atan2(v, u) == pytest.approx(bearing)
    assert math.hypot(u - cam, v) == pytest.approx(distance)
    # and the frame marks it (target ring colour near that point)
    frame = render_frame(s, options=ViewOptions(camera=False))
    col, row = frame.layout.table_px(*targets[1])
    r = int(WANDER.pucks.radius * 4 * 1.4)
    ring = frame.rgb[int(row) - r - 2:int(row) + r + 3, int(col) - r - 2:int(col) + r + 3]
    assert (ring == (0, 170, 170)).all(axis=-1).any()


def test_seek_target_lands_on_a_puck_of_its_colour_when_placed_from_the_sensed_pose(
        ) -> None:
    """On a real SEEKER trial, placing the target from the pose the robot had when it saw
    it (``LastSight``) puts it near a puck of the blob's colour, nearer than the pose now.
    Far blobs are a few pixels whose ground point is coarse, so the bound is for near ones."""
    pytest.importorskip("patchsort.camera.sensor")
    s = Simulation(Config.paper().with_overrides({"robots.count": 3}), seed=3)
    sight = LastSight().attach(s)
    near, sensed_err, now_err = [], [], []
    for _ in range(200):
        s.step(1)
        st = s.state()
        sensed = sight.sensed_state(s)
        assert sensed is not None and sensed.step == st.step - 1
        for c, t, t_now in zip(s.controllers, seek_targets(s, sensed), seek_targets(s),
                               strict=True):
            blob = getattr(c, "target", None)
            if t is None or t_now is None or blob is None or blob.near_robot:
                continue
            same = st.puck_xy[st.puck_colour == blob.colour]
            sensed_err.append(np.hypot(*(same - np.array(t)).T).min())
            now_err.append(np.hypot(*(same - np.array(t_now)).T).min())
            if blob.distance < 60:
                near.append(sensed_err[-1])
    d = WANDER.pucks.diameter
    assert len(near) > 30
    assert max(near) < 1.5 * d and np.median(sensed_err) < d / 2
    assert np.mean(sensed_err) < np.mean(now_err)


def test_drawing_does_not_change_the_trial() -> None:
    a, b = Simulation(WANDER, seed=5), Simulation(WANDER, seed=5)
    for _ in range(5):
        a.step(3)
        b.step(3)
        render_frame(b)
    assert np.array_equal(a.state().robot_xy, b.state().robot_xy)
    assert np.array_equal(a.state().puck_xy, b.state().puck_xy)


def test_every_baseline_state_has_a_tint() -> None:
    from patchsort.control.bhd import State as Bhd
    from patchsort.control.cachecons import State as CacheCons
    from patchsort.control.probseek import State as ProbSeek
    from patchsort.draw.palette import BEHAVIOUR_RGB

    states = {s.value for enum in (Bhd, ProbSeek, CacheCons) for s in enum}
    assert states - BEHAVIOUR_RGB.keys() == set()
