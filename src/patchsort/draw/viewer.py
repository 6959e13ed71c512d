"""The live window: watch a trial, pause it, step it, pick a robot and see its camera.

The picture is ``patchsort.draw.frame.render_frame``, the same one ``patchsort run --video``
records; this module adds only the window, the keys and the timing. pygame is imported
when a viewer is opened, never by the simulation core.

Keys: space pause/resume, right arrow one step (pauses), ``+``/``-`` steps per frame,
tab (shift+tab) next (previous) robot or click one, ``s`` screenshot, ``r`` restart with
the next seed, ``q`` or escape quit. The window can be resized; the picture is scaled to fit.
"""

from __future__ import annotations

import math
import os
import sys
import time
from collections import deque
from collections.abc import Mapping
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from patchsort.config import Config
from patchsort.draw.frame import Frame, LastSight, ViewOptions, render_frame
from patchsort.simulation import Simulation

#: steps per frame that ``+`` and ``-`` move between
SPEEDS = (1, 2, 5, 10, 20, 50, 100, 200, 500, 1000)
INSTALL_HINT = "pip install 'patchsort[viz]' (or pip install pygame)"
DISPLAY_HINT = ("set DISPLAY (or WAYLAND_DISPLAY) to a running display, or SDL_VIDEODRIVER=dummy "
                "to run without one; patchsort run --video records the same view headless")


class ViewerError(RuntimeError):
    """The viewer cannot start (pygame missing, no display); the message says what to do."""


def load_pygame() -> ModuleType:
    """Import pygame quietly, or raise ``ViewerError`` naming what to install."""
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    try:
        import pygame
    except ImportError:
        raise ViewerError(f"patchsort view needs pygame: {INSTALL_HINT}") from None
    return pygame


def display_problem(env: Mapping[str, str] | None = None, platform: str | None = None
                    ) -> str | None:
    """Why no window can open here (None if one probably can): on Linux and BSD a window
    needs an X11 or Wayland display unless SDL is told to use another video driver."""
    env = os.environ if env is None else env
    platform = sys.platform if platform is None else platform
    if not (platform.startswith("linux") or "bsd" in platform):
        return None
    if env.get("DISPLAY") or env.get("WAYLAND_DISPLAY") or env.get("SDL_VIDEODRIVER"):
        return None
    return "no display"


def check_can_view(env: Mapping[str, str] | None = None) -> ModuleType:
    """pygame, if it is installed and a window can open; else one ``ViewerError`` line
    naming everything that is missing."""
    problems = []
    try:
        pygame = load_pygame()
    except ViewerError:
        problems.append(f"pygame is not installed: {INSTALL_HINT}")
    if display_problem(env):
        problems.append(f"no display: {DISPLAY_HINT}")
    if problems:
        raise ViewerError("patchsort view cannot open a window: " + "; ".join(problems))
    return pygame


class Viewer:
    """A pygame window on a running simulation.

    Args:
        config: the trial's configuration.
        seed: the first trial's seed (``r`` restarts with the next one).
        options: sizes of the picture (the window opens at its natural size).
        fps: frames per second the window aims at (0: as fast as possible).
        screenshots: folder for ``s`` screenshots.
        steps_per_frame: initial simulation speed.
    """

    def __init__(self, config: Config, seed: int | None = None, *,
                 options: ViewOptions | None = None, fps: float = 30.0,
                 screenshots: Path | str = ".", steps_per_frame: int = 1) -> None:
        self.pg = check_can_view()
        self.config = config
        self.options = options or ViewOptions()
        self.fps = fps
        self.screenshots = Path(screenshots)
        self.sim = Simulation(config, seed)
        self.sight = LastSight().attach(self.sim)
        self.selected = 0
        self.paused = False
        self.speed = _nearest_speed(steps_per_frame)
        self.running = True
        self.frames = 0
        self.note = ""
        self._note_until = 0.0
        self._rate = _Rate()
        self._fps = _Rate()
        self._frame: Frame | None = None
        self._fit = (1.0, 0, 0)  # scale and offset of the picture in the window
        self._drawn_at = 0.0
        self._open_window()

    # ---- window --------------------------------------------------------------
    def _open_window(self) -> None:
        pg = self.pg
        try:
            pg.display.init()
            frame = self._render()
            self.window = pg.display.set_mode(frame.layout.size, pg.RESIZABLE)
        except pg.error as err:
            pg.display.quit()
            raise ViewerError(f"patchsort view cannot open a window ({err}): "
                              f"{DISPLAY_HINT}") from None
        c = self.config
        pg.display.set_caption(f"patchsort: {c.controller.name}, {c.robots.count} robots")
        self.clock = pg.time.Clock()

    def close(self) -> None:
        """Close the window (safe to call twice)."""
        self.running = False
        self.pg.display.quit()

    # ---- the loop ------------------------------------------------------------
    def run(self, max_frames: int | None = None) -> int:
        """Show frames until the user quits (or ``max_frames`` are shown); returns 0."""
        try:
            while self.running and (max_frames is None or self.frames < max_frames):
                self.frame()
        finally:
            self.close()
        return 0

    def frame(self) -> None:
        """One iteration: handle events, advance the simulation, draw, wait for the clock.

        While paused the picture is redrawn only after an event or every quarter second
        (for the status line), so an idle window costs little.
        """
        events = self.pg.event.get()
        for event in events:
            self.handle(event)
        if not self.running:
            return
        if not self.paused:
            self._advance(self.speed)
        else:
            self._rate.add(0)
        if not self.paused or events or time.monotonic() - self._drawn_at > 0.25:
            self.draw()
        self.frames += 1
        self._fps.add(1)
        self.clock.tick(self.fps)

    def _advance(self, n: int) -> None:
        self.sim.step(n)
        self._rate.add(n)

    # ---- input ---------------------------------------------------------------
    def handle(self, event: Any) -> None:
        """React to one pygame event."""
        pg = self.pg
        if event.type == pg.QUIT:
            self.running = False
        elif event.type == pg.KEYDOWN:
            self._key(event)
        elif event.type == pg.MOUSEBUTTONDOWN and event.button == 1:
            self._click(event.pos)
        elif event.type in (pg.VIDEORESIZE, pg.WINDOWSIZECHANGED):
            self._fit_to(self.window.get_size())

    def _key(self, event: Any) -> None:
        pg, key = self.pg, event.key
        if key in (pg.K_q, pg.K_ESCAPE):
            self.running = False
        elif key == pg.K_SPACE:
            self.paused = not self.paused
        elif key == pg.K_RIGHT:
            self.paused = True
            self._advance(1)
        elif key in (pg.K_PLUS, pg.K_EQUALS, pg.K_KP_PLUS):
            self.speed = _next_speed(self.speed, +1)
        elif key in (pg.K_MINUS, pg.K_KP_MINUS):
            self.speed = _next_speed(self.speed, -1)
        elif key == pg.K_TAB:
            step = -1 if event.mod & pg.KMOD_SHIFT else 1
            self.selected = (self.selected + step) % self.sim.config.robots.count
        elif key == pg.K_s:
            try:
                self._show(f"saved {self.screenshot()}")
            except OSError as err:  # a read-only folder must not end the session
                self._show(f"screenshot failed: {err}", seconds=5)
        elif key == pg.K_r:
            self.restart()

    def _click(self, pos: tuple[int, int]) -> None:
        robot = self.robot_at(pos)
        if robot is not None:
            self.selected = robot

    def robot_at(self, pos: tuple[int, int]) -> int | None:
        """The robot under window pixel ``pos`` (within a robot length), if any."""
        if self._frame is None:
            return None
        scale, ox, oy = self._fit
        x, y = self._frame.layout.table_point((pos[0] - ox) / scale, (pos[1] - oy) / scale)
        d = np.hypot(*(self.sim.state().robot_xy - np.array([x, y])).T)
        if d.size == 0:
            return None
        i = int(np.argmin(d))
        return i if d[i] <= self.config.robots.length else None

    # ---- actions -------------------------------------------------------------
    def restart(self) -> None:
        """A new trial with the next seed, same config."""
        self.sim = Simulation(self.config, self.sim.seed + 1)
        self.sight = LastSight().attach(self.sim)
        self.selected = min(self.selected, self.config.robots.count - 1)
        self._rate = _Rate()
        self._show(f"restarted with seed {self.sim.seed}")

    def screenshot(self) -> Path:
        """Save the current picture (full resolution) as a PNG; returns its path."""
        from PIL import Image

        frame = self._frame or self._render()
        self.screenshots.mkdir(parents=True, exist_ok=True)
        path = self.screenshots / f"patchsort-seed{self.sim.seed}-step{self.sim.steps_done:06d}.png"
        Image.fromarray(frame.rgb).save(path)
        print(f"screenshot -> {path}")
        return path

    def _show(self, note: str, seconds: float = 2.5) -> None:
        self.note = note
        self._note_until = time.monotonic() + seconds

    # ---- drawing -------------------------------------------------------------
    def _render(self) -> Frame:
        fps = self._fps.value()
        notes = [f"{self.speed} step/frame" + ("" if fps is None else f", {fps:.0f} fps")]
        if self.paused:
            notes.insert(0, "PAUSED")
        if self.note and time.monotonic() < self._note_until:
            notes.append(self.note)
        self._frame = render_frame(self.sim, self.selected, self.options, sight=self.sight,
                                   steps_per_second=self._rate.value(), note="   ".join(notes))
        return self._frame

    def draw(self) -> None:
        """Compose the picture and show it, scaled to the window."""
        pg = self.pg
        frame = self._render()
        h, w = frame.rgb.shape[:2]
        surface = pg.image.frombuffer(np.ascontiguousarray(frame.rgb), (w, h), "RGB")
        win_w, win_h = self.window.get_size()
        self._fit_to((win_w, win_h))
        scale, ox, oy = self._fit
        if scale != 1.0:
            size = (max(1, int(w * scale)), max(1, int(h * scale)))
            surface = pg.transform.smoothscale(surface, size)
            self.window.fill((0, 0, 0))
        self.window.blit(surface, (ox, oy))
        pg.display.flip()
        self._drawn_at = time.monotonic()

    def _fit_to(self, window: tuple[int, int]) -> None:
        if self._frame is None:
            return
        w, h = self._frame.layout.size
        scale = min(window[0] / w, window[1] / h)
        if math.isclose(scale, 1.0, abs_tol=1e-9):
            scale = 1.0
        self._fit = (scale, int((window[0] - w * scale) // 2), int((window[1] - h * scale) // 2))


class _Rate:
    """Events per wall-clock second over the last ``window`` seconds (steps/s, frames/s)."""

    def __init__(self, window: float = 1.0) -> None:
        self.window = window
        self._events: deque[tuple[float, int]] = deque()

    def add(self, count: int = 1, now: float | None = None) -> None:
        now = time.perf_counter() if now is None else now
        self._events.append((now, count))
        while len(self._events) > 2 and now - self._events[0][0] > self.window:
            self._events.popleft()

    def value(self) -> float | None:
        if len(self._events) < 2:
            return None
        span = self._events[-1][0] - self._events[0][0]
        counted = sum(c for _, c in list(self._events)[1:])
        return counted / span if span > 0 else None


def _nearest_speed(n: int) -> int:
    return min(SPEEDS, key=lambda s: abs(s - n))


def _next_speed(speed: int, direction: int) -> int:
    i = SPEEDS.index(_nearest_speed(speed))
    return SPEEDS[max(0, min(len(SPEEDS) - 1, i + direction))]
