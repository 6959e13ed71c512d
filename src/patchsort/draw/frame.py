"""One picture of a running simulation: the view the live window shows and videos record.

``render_frame`` composes the table from above (robots tinted by behaviour, seek targets
marked), the selected robot's camera panel beside it, and a status line. The window
(``viewer``) and the recordings (``video``) call the same function, so a recording shows
exactly what a user watches.

>>> from patchsort import Config, Simulation
>>> cfg = Config.paper().with_overrides({"controller.name": "wander"})
>>> frame = render_frame(Simulation(cfg, seed=1), options=ViewOptions(camera=False))
>>> frame.rgb.shape[0] % 2 == 0 and frame.rgb.shape[1] % 2 == 0
True
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from patchsort.draw.camera import draw_camera, photo_view
from patchsort.draw.palette import BACKGROUND_RGB, MASKED_RGB, colour_view, label_palette
from patchsort.draw.world import TableView, draw_world
from patchsort.metrics import sorting_metrics
from patchsort.simulation import Simulation
from patchsort.world.bodies import RobotGeometry
from patchsort.world.state import WorldState

STATUS_RGB = (230, 230, 230)


# ---- composing one frame ------------------------------------------------------
@dataclass(frozen=True)
class ViewOptions:
    """What a frame shows and how large.

    Attributes:
        scale: table pixels per cm.
        magnify: camera panel pixels per camera pixel.
        camera: show the selected robot's camera panel.
        photo: the camera panel in the photo-like view (``draw.camera.photo_view``: the
            cream table, the pucks' white sides under coloured tops, the own blue
            gripper); off: the colour view of the label image, one colour per label.
        overlays: draw the camera overlays (zones, blobs, target) and the table's seek
            targets; off gives the bare views (tests compare those exactly).
        status: draw the status line.
        gap: pixels between table and camera panel, and around the frame.
        status_height: pixels of the status line.
    """

    scale: float = 4.0
    magnify: int = 4
    camera: bool = True
    photo: bool = True
    overlays: bool = True
    status: bool = True
    gap: int = 6
    status_height: int = 20


@dataclass(frozen=True)
class FrameLayout:
    """Where the parts of a frame are, in frame pixels (column, row).

    Attributes:
        size: (width, height) of the whole frame; both even, as video codecs need.
        table: maps table cm to pixels of the table image.
        table_origin: top-left of the table image in the frame.
        camera_origin: top-left of the camera panel (None without a panel).
        camera_size: (width, height) of the camera panel.
        status_origin: top-left of the status line (None without one).
    """

    size: tuple[int, int]
    table: TableView
    table_origin: tuple[int, int]
    camera_origin: tuple[int, int] | None
    camera_size: tuple[int, int]
    status_origin: tuple[int, int] | None

    def table_px(self, x: float, y: float) -> tuple[float, float]:
        """Frame pixel of the table point (x, y) cm."""
        cx, cy = self.table.px(x, y)
        return (cx + self.table_origin[0], cy + self.table_origin[1])

    def table_point(self, col: float, row: float) -> tuple[float, float]:
        """Table point (cm) under the frame pixel (col, row)."""
        s = self.table.scale
        u, v = col - self.table_origin[0], row - self.table_origin[1]
        return (u / s - self.table.half_l, self.table.half_w - v / s)


@dataclass(frozen=True)
class Frame:
    """A composed picture and its layout."""

    rgb: np.ndarray
    layout: FrameLayout


def render_frame(sim: Simulation, selected: int = 0, options: ViewOptions | None = None,
                 *, sight: LastSight | None = None, steps_per_second: float | None = None,
                 note: str = "") -> Frame:
    """The view of ``sim`` now: table, the camera panel of robot ``selected``, status line.

    Args:
        sim: the simulation to draw. Drawing never changes the trial: a camera render it
            needs is the one the next step would make, and that step reuses it.
        selected: index of the robot whose camera is shown and outlined.
        options: sizes and what to show.
        sight: an observer attached to ``sim``; with it the camera panel shows the frame
            the robots decided on in the last step, and the seek targets are placed from
            the poses they had then (without it: the current view and poses).
        steps_per_second: shown in the status line when given.
        note: extra text at the end of the status line (e.g. "paused").
    """
    opt = options or ViewOptions()
    state = sim.state()
    sensed = None if sight is None else sight.sensed_state(sim)
    targets = seek_targets(sim, sensed) if opt.overlays else None
    table = draw_world(state, sim.config, scale=opt.scale, behaviours=sim.behaviours(),
                       targets=targets, selected=selected)
    panel = camera_panel(sim, selected, opt, sensed) if opt.camera else None
    view = TableView(sim.config, opt.scale)
    layout = frame_layout(view, None if panel is None else panel.shape, opt)
    rgb = _canvas(layout.size, BACKGROUND_RGB)
    _paste(rgb, table, layout.table_origin)
    if panel is not None and layout.camera_origin is not None:
        _paste(rgb, panel, layout.camera_origin)
    if layout.status_origin is not None:
        text = status_text(sim, selected, steps_per_second, note)
        _draw_status(rgb, layout.status_origin, text)
    return Frame(rgb, layout)


def compose_frame(sim: Simulation, selected: int = 0, options: ViewOptions | None = None,
                  **kwargs: Any) -> np.ndarray:
    """``render_frame(...).rgb``: the frame as an (H, W, 3) uint8 array."""
    return render_frame(sim, selected, options, **kwargs).rgb


def frame_layout(view: TableView, panel_shape: tuple[int, ...] | None,
                 opt: ViewOptions) -> FrameLayout:
    """Place the table at the left, the camera panel right of it, the status line below."""
    g = opt.gap
    tw, th = view.size
    ph, pw = (0, 0) if panel_shape is None else panel_shape[:2]
    width = g + tw + (g + pw if panel_shape is not None else 0) + g
    top_h = max(th, ph)
    height = g + top_h + (opt.status_height if opt.status else g)
    width += width % 2
    height += height % 2
    cam = (g + tw + g, g) if panel_shape is not None else None
    status = (g, g + top_h) if opt.status else None
    return FrameLayout((width, height), view, (g, g + (top_h - th) // 2), cam, (pw, ph),
                       status)


def _canvas(size: tuple[int, int], colour: tuple[int, int, int]) -> np.ndarray:
    """A (height, width, 3) image of one colour (row by row: a pixel-wise broadcast of a
    3-tuple is ten times slower, which matters at 30 frames per second)."""
    row = np.empty((size[0], 3), dtype=np.uint8)
    row[:] = colour
    rgb = np.empty((size[1], size[0], 3), dtype=np.uint8)
    rgb[:] = row
    return rgb


def _paste(dst: np.ndarray, src: np.ndarray, origin: tuple[int, int]) -> None:
    x, y = origin
    h = min(src.shape[0], dst.shape[0] - y)
    w = min(src.shape[1], dst.shape[1] - x)
    dst[y:y + h, x:x + w] = src[:h, :w, :3]


def _draw_status(rgb: np.ndarray, origin: tuple[int, int], text: str) -> None:
    x, y = origin
    strip = Image.fromarray(rgb[y:, :])
    ImageDraw.Draw(strip).text((x, 3), text, fill=STATUS_RGB, font=_font())
    rgb[y:, :] = np.asarray(strip)


@functools.cache
def _font() -> ImageFont.ImageFont | ImageFont.FreeTypeFont:
    """Pillow's built-in font at a readable size (bitmap fallback without FreeType)."""
    try:
        return ImageFont.load_default(size=13)
    except (AttributeError, ImportError, OSError):
        return ImageFont.load_default()


def status_text(sim: Simulation, selected: int, steps_per_second: float | None = None,
                note: str = "") -> str:
    """Step, simulated time, completion, clusters, speed, seed and the selected robot."""
    state = sim.state()
    m = sorting_metrics(state.puck_xy, state.puck_colour, sim.config)
    seconds = state.step * sim.config.physics.substeps * sim.config.physics.dt
    parts = [f"step {state.step}", f"t {seconds:.1f} s", f"completion {m.completion:.1f} %",
             f"clusters {m.n_clusters}"]
    if steps_per_second is not None:
        parts.append(f"{steps_per_second:.0f} steps/s")
    parts.append(f"seed {sim.seed}")
    if 0 <= selected < len(sim.controllers):
        parts.append(f"robot {selected}: {sim.behaviours()[selected]}")
    if note:
        parts.append(note)
    return "   ".join(parts)


# ---- seek targets on the table ------------------------------------------------
class LastSight:
    """An observer remembering the world state the robots sensed for their latest decision.

    In a step, each robot senses the state left by the previous step and chooses its
    colour-seek target in that camera frame; one step later the robot has moved and turned
    (up to 0.3 rad, some 15 camera pixels). Drawing the target from the sensed state keeps
    it on the blob and the puck it was chosen from. The state is kept only before steps
    that end on a multiple of ``every`` (the steps a recording draws); taking it changes
    nothing in the trial (the step takes the same snapshot for its own sensing unless every
    robot is replaying a planned cycle).
    """

    def __init__(self, every: int = 1) -> None:
        self.every = every
        self._pending: WorldState | None = None  # the state the next step will sense
        self._sensed: WorldState | None = None  # the state the last step sensed

    def attach(self, sim: Simulation) -> LastSight:
        """Watch ``sim`` from now on (returns self)."""
        self._pending = sim.state() if self.every == 1 else None
        self._sensed = None
        sim.observers.append(self)
        return self

    def __call__(self, sim: Simulation) -> None:
        k = sim.steps_done
        if self._pending is not None and self._pending.step == k - 1:
            self._sensed = self._pending
        if (k + 1) % self.every == 0:
            self._pending = sim.state()

    def sensed_state(self, sim: Simulation) -> WorldState | None:
        """The state ``sim``'s robots sensed in the last step (None if not kept)."""
        st = self._sensed
        return st if st is not None and st.step == sim.steps_done - 1 else None


def seek_targets(sim: Simulation, sensed: WorldState | None = None
                 ) -> list[tuple[float, float] | None]:
    """Per robot, the table point of its colour-seek target (None when it has none).

    Args:
        sim: the simulation.
        sensed: the state the targets were seen in (``LastSight``); default: now.
    """
    front = RobotGeometry.from_config(sim.config).camera_x
    state = sim.state() if sensed is None else sensed
    out: list[tuple[float, float] | None] = []
    for i, c in enumerate(sim.controllers):
        blob = c.target
        if blob is None or not (math.isfinite(blob.bearing) and math.isfinite(blob.distance)):
            out.append(None)
            continue
        u, v = blob_ground_point(blob.bearing, blob.distance, front)
        x, y = (float(a) for a in state.robot_xy[i])
        h = float(state.robot_heading[i])
        out.append((x + math.cos(h) * u - math.sin(h) * v, y + math.sin(h) * u + math.cos(h) * v))
    return out


def blob_ground_point(bearing: float, distance: float, camera_x: float) -> tuple[float, float]:
    """A blob's ground point (x, y) in the robot frame (origin at the body centre).

    Vision reports ``bearing = atan2(y, x)`` in the robot frame and ``distance`` from the
    camera at ``(camera_x, 0)``; the point is the ray's intersection with that circle
    ahead: r^2 - 2 r c cos(b) + c^2 - d^2 = 0.
    """
    c = camera_x
    cb, sb = math.cos(bearing), math.sin(bearing)
    r = c * cb + math.sqrt(max(0.0, distance * distance - (c * sb) ** 2))
    return (r * cb, r * sb)


# ---- the camera panel ---------------------------------------------------------
def labels_rgb(labels: np.ndarray, colours: Sequence[str], magnify: int = 1) -> np.ndarray:
    """The colour view of a label image, each pixel a ``magnify`` x ``magnify`` square."""
    rgb = colour_view(labels, label_palette(colours))
    if magnify > 1:
        rgb = rgb.repeat(magnify, axis=0).repeat(magnify, axis=1)
    return rgb


def camera_panel(sim: Simulation, selected: int, opt: ViewOptions,
                 sensed: WorldState | None = None) -> np.ndarray:
    """The selected robot's camera view, as the paper's figures draw it (on the photo-like
    view unless ``opt.photo`` is off).

    Args:
        sim: the simulation.
        selected: the robot.
        opt: magnification, the view and overlays.
        sensed: the state the robots sensed for the last step (``LastSight``): show the
            frame the robot decided on then, instead of rendering the current state. A
            robot that replayed a planned cycle did not look; it is shown what it would
            have seen.
    """
    cam = sim.config.camera
    if not 0 <= selected < len(sim.controllers):
        return _placeholder(cam.width * opt.magnify, cam.height * opt.magnify,
                            "no camera view (no robot selected)")
    labels, percept, seen = _view_of(sim, selected, sensed)
    rgb = photo_view(sim.sensor.camera, labels[None], seen, [selected])[0] if opt.photo else None
    if not opt.overlays:
        if rgb is None:
            return labels_rgb(labels, sim.state().colours, opt.magnify)
        return rgb.repeat(opt.magnify, axis=0).repeat(opt.magnify, axis=1)
    target = sim.controllers[selected].target
    return np.asarray(draw_camera(labels, sim.sensor.calibration, percept,
                                  magnify=opt.magnify, target=target, rgb=rgb),
                      dtype=np.uint8)


def _view_of(sim: Simulation, selected: int, sensed: WorldState | None
             ) -> tuple[np.ndarray, Any, WorldState]:
    """Label image and percept of one robot, and the state it is of: of the state its
    last decision sensed when given (the frame that step rendered, or, for a robot whose
    frame that step skipped, a render of it), else of the state now."""
    rendered = any(c.needs_percept for c in sim.controllers)
    if sensed is not None and rendered:
        step, robots = sim.last_frames
        if step == sensed.step and selected in robots:
            labels = np.array(sim.sensor.labels[selected])
            return labels, sim.sensor.percepts(labels[None])[0], sensed
        percept = sim.sensor.sense(sensed, [selected])[0]
        return np.array(sim.sensor.labels[selected]), percept, sensed
    percept = sim.percepts()[selected]
    return np.array(sim.sensor.labels[selected]), percept, sim.state()


def _placeholder(width: int, height: int, text: str) -> np.ndarray:
    img = Image.new("RGB", (width, height), MASKED_RGB)
    ImageDraw.Draw(img).text((8, height // 2 - 6), text, fill=STATUS_RGB)
    return np.asarray(img, dtype=np.uint8)
