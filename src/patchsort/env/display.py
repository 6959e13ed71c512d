"""Pictures of an environment: the ``state()`` top view and the two render modes.

``"rgb_array"`` returns the viewer's frame (``patchsort.draw.frame.compose_frame``: the table,
robot 0's camera panel, the status line) as an array; ``"human"`` shows that frame in a
pygame window opened on the first render. Where no window can open (no display, no
pygame) the human mode warns once and shows nothing, so building and stepping such an env
on a headless machine never fails. Drawing reads the simulation and changes nothing in it.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from patchsort.config import Config
from patchsort.draw.world import TableView, draw_world
from patchsort.simulation import Simulation
from patchsort.world.state import WorldState


def top_view_shape(config: Config, scale: float) -> tuple[int, int, int]:
    """(H, W, 3) of the top view at ``scale`` px/cm."""
    width, height = TableView(config, scale).size
    return (height, width, 3)


def top_view(state: WorldState, config: Config, scale: float) -> np.ndarray:
    """The global top view: pucks in their colours, robots with heading and gripper."""
    return draw_world(state, config, scale=scale, label_robots=False)


def frame(sim: Simulation) -> np.ndarray:
    """The viewer's picture of the simulation now, (H, W, 3) uint8."""
    from patchsort.draw.frame import compose_frame

    return compose_frame(sim, 0)


class HumanWindow:
    """A pygame window showing frames, or nothing (one warning) where none can open."""

    def __init__(self) -> None:
        self._pg: Any = None
        self._screen: Any = None
        self._failed = False

    def show(self, rgb: np.ndarray) -> None:
        """Show one frame (opens the window first)."""
        if self._failed:
            return
        if self._screen is None and not self._open(rgb.shape[1], rgb.shape[0]):
            return
        pg = self._pg
        pg.event.pump()  # keep the window responsive
        surface = pg.surfarray.make_surface(np.ascontiguousarray(rgb.transpose(1, 0, 2)))
        self._screen.blit(surface, (0, 0))
        pg.display.flip()

    def _open(self, width: int, height: int) -> bool:
        from patchsort.draw.viewer import DISPLAY_HINT, ViewerError, display_problem, load_pygame

        try:
            if display_problem():
                raise ViewerError(f"no display: {DISPLAY_HINT}")
            pg = load_pygame()
            try:
                pg.display.init()
                self._screen = pg.display.set_mode((width, height))
            except pg.error as err:
                raise ViewerError(f"cannot open a window ({err}): {DISPLAY_HINT}") from None
            pg.display.set_caption("patchsort env")
            self._pg = pg
            return True
        except ViewerError as err:
            self._failed = True
            warnings.warn(f"render_mode='human' shows nothing here: {err}", stacklevel=3)
            return False

    def close(self) -> None:
        if self._pg is not None:
            self._pg.display.quit()
        self._pg = self._screen = None


class Rendering:
    """What both environments share over ``self.core`` (the ``Core``): the resolved
    config, the episode's simulation and the render modes (a mixin)."""

    core: Any
    render_mode: str | None
    _window: HumanWindow | None = None

    @property
    def config(self) -> Config:
        """The resolved config of every episode."""
        return self.core.config

    @property
    def simulation(self) -> Simulation | None:
        """The episode's ``Simulation`` (read it; stepping it directly desynchronises)."""
        return self.core.sim

    def render(self) -> np.ndarray | None:
        """The viewer's frame: an array in "rgb_array" mode, a window in "human" mode."""
        if self.render_mode is None or self.core.sim is None:
            return None
        rgb = frame(self.core.sim)
        if self.render_mode == "rgb_array":
            return rgb
        if self._window is None:
            self._window = HumanWindow()
        self._window.show(rgb)
        return None

    def _show(self) -> None:
        """After a reset or step: the human mode draws by itself, as Gymnasium's do."""
        if self.render_mode == "human":
            self.render()

    def close(self) -> None:
        if self._window is not None:
            self._window.close()
            self._window = None

    def __getstate__(self) -> dict[str, Any]:
        """Everything but the window: a copy opens its own when it renders."""
        state = self.__dict__.copy()
        state.pop("_window", None)
        return state
