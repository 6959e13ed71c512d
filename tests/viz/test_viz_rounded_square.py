"""The drawings show the table's shape: the rounded square's floor where the stadium has
none, its rounded corners, in the top view and in the viewer's composed frame."""

from __future__ import annotations

import numpy as np
import pytest

from patchsort import Config, Simulation
from patchsort.cli import main
from patchsort.draw.frame import ViewOptions, render_frame
from patchsort.draw.palette import BACKGROUND_RGB, TABLE_RGB
from patchsort.draw.world import TableView, draw_world
from patchsort.world.state import WorldState

#: table points (cm) and whether the rounded square's floor covers them: beyond the
#: stadium's width, near a corner inside the rounded part, and in the corner's cut-off tip
POINTS = {(0.0, 80.0): True, (-85.0, 85.0): True, (91.5, -91.5): False, (92.0, 0.0): True}


def empty(config: Config) -> WorldState:
    return WorldState(0, np.zeros((0, 2)), np.zeros(0, np.int64), np.zeros((0, 2)),
                      np.zeros(0), tuple(config.pucks.colours))


def colour_at(rgb: np.ndarray, view: TableView, x: float, y: float) -> tuple[int, ...]:
    col, row = view.px(x, y)
    return tuple(int(v) for v in rgb[int(round(row)), int(round(col))])


@pytest.mark.parametrize("scale", [2.0, 4.0])
def test_top_view_draws_the_rounded_square(scale: float) -> None:
    cfg = Config.paper().with_overrides({"table.shape": "rounded_square"})
    rgb = draw_world(empty(cfg), cfg, scale=scale)
    view = TableView(cfg, scale)
    assert rgb.shape[:2] == (view.size[1], view.size[0]) and view.size[0] == view.size[1]
    for (x, y), on_table in POINTS.items():
        want = TABLE_RGB if on_table else BACKGROUND_RGB
        assert colour_at(rgb, view, x, y) == want, (x, y)
    stadium = Config.paper()
    flat = draw_world(empty(stadium), stadium, scale=scale)
    assert colour_at(flat, TableView(stadium, scale), 0.0, 54.0) == TABLE_RGB
    assert flat.shape[0] < 0.7 * rgb.shape[0]  # the stadium's picture is 111 cm tall


def test_the_viewers_frame_shows_the_square() -> None:
    cfg = Config.paper().with_overrides({"table.shape": "rounded_square",
                                         "controller.name": "wander", "robots.count": 2,
                                         "layout.pucks": [], "layout.robots": [[0.0, 0.0, 0.0],
                                                                               [40.0, 0.0, 0.0]]})
    opt = ViewOptions(scale=2.0, camera=False, overlays=False)
    frame = render_frame(Simulation(cfg, seed=1), options=opt)
    for (x, y), on_table in POINTS.items():
        col, row = frame.layout.table_px(x, y)
        got = tuple(int(v) for v in frame.rgb[int(round(row)), int(round(col))])
        assert got == (TABLE_RGB if on_table else BACKGROUND_RGB), (x, y)


def test_view_runs_headless_on_the_rounded_square() -> None:
    argv = ["view", "--controller", "wander", "--set", "table.shape=rounded_square",
            "--scale", "1", "--fps", "0", "--max-frames", "2"]
    assert main(argv) == 0
