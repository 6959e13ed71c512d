"""The live viewer driven by posted pygame events (SDL's dummy video driver, no screen)."""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from patchsort import Config
from patchsort.cli import main
from patchsort.draw.frame import ViewOptions
from patchsort.draw.viewer import Viewer, ViewerError, check_can_view, display_problem

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
pygame = pytest.importorskip("pygame")

WANDER = Config.paper().with_overrides({"controller.name": "wander", "robots.count": 3})


@pytest.fixture
def viewer(tmp_path: Path) -> Iterator[Viewer]:
    v = Viewer(WANDER, seed=4, options=ViewOptions(scale=2, magnify=2), fps=0,
               screenshots=tmp_path)
    pygame.event.clear()
    yield v
    v.close()


def key(k: int, mod: int = 0) -> None:
    pygame.event.post(pygame.event.Event(pygame.KEYDOWN, key=k, mod=mod))


def test_running_viewer_advances_one_step_per_frame(viewer: Viewer) -> None:
    for _ in range(3):
        viewer.frame()
    assert viewer.sim.steps_done == 3


def test_pause_stops_the_step_counter_and_right_arrow_steps_exactly_one(viewer: Viewer
                                                                        ) -> None:
    viewer.frame()
    key(pygame.K_SPACE)
    viewer.frame()
    paused_at = viewer.sim.steps_done
    for _ in range(4):
        viewer.frame()
    assert viewer.paused and viewer.sim.steps_done == paused_at
    key(pygame.K_RIGHT)
    viewer.frame()
    assert viewer.sim.steps_done == paused_at + 1
    viewer.frame()
    assert viewer.sim.steps_done == paused_at + 1
    key(pygame.K_SPACE)
    viewer.frame()
    assert not viewer.paused and viewer.sim.steps_done == paused_at + 2


def test_plus_and_minus_change_steps_per_frame(viewer: Viewer) -> None:
    key(pygame.K_PLUS)
    key(pygame.K_EQUALS)
    viewer.frame()
    assert viewer.speed == 5 and viewer.sim.steps_done == 5
    key(pygame.K_MINUS)
    viewer.frame()
    assert viewer.speed == 2 and viewer.sim.steps_done == 7
    for _ in range(5):
        key(pygame.K_MINUS)
    viewer.frame()
    assert viewer.speed == 1


def test_tab_and_click_select_a_robot(viewer: Viewer) -> None:
    key(pygame.K_TAB)
    viewer.frame()
    assert viewer.selected == 1
    key(pygame.K_TAB, pygame.KMOD_SHIFT)
    key(pygame.K_TAB, pygame.KMOD_SHIFT)
    viewer.frame()
    assert viewer.selected == 2
    key(pygame.K_SPACE)  # pause so the robot stays where it is drawn
    viewer.frame()
    assert viewer._frame is not None
    x, y = viewer.sim.state().robot_xy[1]
    col, row = viewer._frame.layout.table_px(x, y)
    pygame.event.post(pygame.event.Event(pygame.MOUSEBUTTONDOWN, button=1,
                                         pos=(int(col), int(row))))
    viewer.frame()
    assert viewer.selected == 1


def test_click_maps_through_a_resized_window(viewer: Viewer) -> None:
    key(pygame.K_SPACE)
    viewer.frame()
    w, h = viewer.window.get_size()
    viewer.window = pygame.display.set_mode((w // 2, h), pygame.RESIZABLE)
    viewer.frame()
    scale, ox, oy = viewer._fit
    assert scale == pytest.approx(0.5, abs=0.01) and oy > 0
    assert viewer._frame is not None
    x, y = viewer.sim.state().robot_xy[2]
    col, row = viewer._frame.layout.table_px(x, y)
    assert viewer.robot_at((int(col * scale + ox), int(row * scale + oy))) == 2


def test_s_saves_a_screenshot_and_r_restarts_with_the_next_seed(viewer: Viewer,
                                                                 tmp_path: Path) -> None:
    viewer.frame()
    key(pygame.K_s)
    viewer.frame()
    shots = list(tmp_path.glob("patchsort-seed4-step*.png"))
    assert len(shots) == 1
    key(pygame.K_r)
    key(pygame.K_SPACE)
    viewer.frame()
    assert viewer.sim.seed == 5 and viewer.sim.steps_done == 0


@pytest.mark.parametrize("quit_event", ["q", "escape", "window"])
def test_quit_closes_cleanly(tmp_path: Path, quit_event: str) -> None:
    v = Viewer(WANDER, seed=1, options=ViewOptions(scale=1, magnify=1), fps=0,
               screenshots=tmp_path)
    pygame.event.clear()
    v.frame()
    if quit_event == "window":
        pygame.event.post(pygame.event.Event(pygame.QUIT))
    else:
        key(pygame.K_q if quit_event == "q" else pygame.K_ESCAPE)
    assert v.run(max_frames=1000) == 0
    assert v.frames == 1 and v.sim.steps_done == 1
    assert not pygame.display.get_init()


def test_view_command_runs_headless_for_some_frames(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["view", "--controller", "wander", "--scale", "1", "--fps", "0", "--max-frames", "3"]
    assert main(argv) == 0


# ---- cannot view: no pygame, no display ------------------------------------------
def _one_line_error(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: ")
    return err


def test_without_pygame_view_says_what_to_install(monkeypatch: pytest.MonkeyPatch,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setitem(sys.modules, "pygame", None)  # makes ``import pygame`` fail
    assert main(["view", "--controller", "wander"]) == 2
    assert "pip install 'patchsort[viz]'" in _one_line_error(capsys)


def test_without_a_display_view_says_what_to_set(monkeypatch: pytest.MonkeyPatch,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    for var in ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER"):
        monkeypatch.delenv(var, raising=False)
    monkeypatch.setattr(sys, "platform", "linux")
    assert main(["view", "--controller", "wander"]) == 2
    err = _one_line_error(capsys)
    assert "DISPLAY" in err and "SDL_VIDEODRIVER=dummy" in err


def test_without_either_one_line_names_both(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "pygame", None)
    with pytest.raises(ViewerError) as info:
        check_can_view(env={})
    msg = str(info.value)
    assert "\n" not in msg and "pip install" in msg and "DISPLAY" in msg


def test_display_problem_only_where_a_display_server_is_needed() -> None:
    assert display_problem({}, "linux") == "no display"
    assert display_problem({"DISPLAY": ":0"}, "linux") is None
    assert display_problem({"SDL_VIDEODRIVER": "dummy"}, "linux") is None
    assert display_problem({}, "win32") is None and display_problem({}, "darwin") is None


def test_paused_window_without_events_is_not_redrawn_every_frame(viewer: Viewer,
                                                                 monkeypatch: pytest.MonkeyPatch
                                                                 ) -> None:
    key(pygame.K_SPACE)
    viewer.frame()
    draws: list[int] = []
    real_draw = viewer.draw
    monkeypatch.setattr(viewer, "draw", lambda: (draws.append(1), real_draw()))
    for _ in range(5):
        viewer.frame()
    assert draws == []
    key(pygame.K_TAB)
    viewer.frame()
    assert draws == [1]


def test_window_shows_the_composed_frame(viewer: Viewer) -> None:
    viewer.frame()
    assert viewer._frame is not None
    shown = pygame.surfarray.array3d(viewer.window).transpose(1, 0, 2)
    assert np.array_equal(shown, viewer._frame.rgb)
