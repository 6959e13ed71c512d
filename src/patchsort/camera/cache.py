"""A config's ``Camera``: everything derived from one camera config, built on first use,
kept in one bounded cache.

A config's camera (lens, mounting, resolution), robot, pucks, table and the zones the
behaviours read fix the calibration, and with it the renderer's tables, the derived
colour-back-up thresholds, a lone puck's blob areas by range and the local map's pixel
tables. Each costs from milliseconds to seconds, and every trial and sensor of that
camera in a process shares them, so they are cached properties of one ``Camera``,
and ``camera_for(config)`` keeps the ``CAMERAS`` most recently used cameras by
``camera_key(config)``: one bounded cache for all of them.

(Not "camera model": the config's ``camera.model`` names the lens model of ``camera.lens``.)

The builders (``build_calibration``, ``build_render_tables``, ``derive_thresholds``,
``single_puck_area``, ``local_map_tables``) take what they need as arguments and cache
nothing; this module, the top of ``camera/`` but for the sensor, is the one place that
binds a config to them.

>>> from patchsort import Config
>>> camera = camera_for(Config.paper())
>>> camera.calibration.shape, camera is camera_for(Config.paper())
((120, 160), True)
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable
from functools import cached_property
from typing import Generic, TypeVar

import numpy as np

from patchsort.camera.calibration import Calibration, build_calibration
from patchsort.camera.look import masked_surfaces
from patchsort.camera.occupancy import LocalMapTables, local_map_tables
from patchsort.camera.puck_area import single_puck_area
from patchsort.camera.render_tables import RenderTables, build_render_tables
from patchsort.camera.thresholds import Thresholds, derive_thresholds
from patchsort.config import Config

K = TypeVar("K")
V = TypeVar("V")

#: cameras kept per process (one of the default camera holds about 3 MB of tables)
CAMERAS = 16


def camera_key(config: Config) -> str:
    """What a ``Camera`` depends on: the camera, robot, pucks, table and zone settings,
    and the local map's window (``controller.vfh``).

    Configs with one key share one ``Camera``, so every cached property must read only
    sections of its config (a trial's seed, length or controller name do not change it).
    """
    c = config.controller
    parts = [config.robots, config.pucks, config.table, c.colour_back_up,
             c.steer_away, c.colour_seek, c.vfh]
    # the colour model of photos changes no table of the camera: configs differing only
    # in it share one Camera (and the keys of configs without one are as they were)
    camera = config.camera.model_dump_json(exclude={"colour_model"})
    return "|".join([camera, *(p.model_dump_json() for p in parts)])


class Camera:
    """One camera config's derived objects, each built when first read.

    Args:
        config: a config of this camera (any of those sharing its ``camera_key``).

    Attributes:
        config: the config the camera was built from.
    """

    def __init__(self, config: Config) -> None:
        self.config = config

    @cached_property
    def calibration(self) -> Calibration:
        """The per-pixel geometry and zones (``camera.calibration``)."""
        return build_calibration(self.config)

    @cached_property
    def render_tables(self) -> RenderTables:
        """The renderer's static tables of the calibration (``camera.render_tables``)."""
        return build_render_tables(self.config, self.calibration)

    @cached_property
    def masked_surfaces(self) -> np.ndarray:
        """What each masked pixel shows on a photo: outside the image circle, the own
        body, or the room (``camera.look``: the photo-like pictures)."""
        return masked_surfaces(self.calibration)

    @cached_property
    def thresholds(self) -> Thresholds:
        """tau_match and tau_no_match derived by the paper's rule, with the evidence
        (``camera.thresholds``; raises ConfigError for a BZ imaging no near floor)."""
        return derive_thresholds(self.calibration, self.config)

    @cached_property
    def puck_areas(self) -> tuple[np.ndarray, np.ndarray]:
        """(ranges, areas): a lone puck's mean blob area by range (``camera.puck_area``)."""
        return single_puck_area(self.calibration, self.render_tables)

    @cached_property
    def map_tables(self) -> LocalMapTables:
        """The local-map kernel's pixel and cell tables (``camera.occupancy``)."""
        return local_map_tables(self.calibration, self.config)


class BoundedCache(Generic[K, V]):
    """At most ``size`` values by key, the least recently used dropped first.

    ``functools.lru_cache`` would key on the config itself, which is not hashable and
    carries fields a camera does not depend on; this keys on ``camera_key`` and builds
    from the config. A lock keeps two threads from building one value twice.
    """

    def __init__(self, size: int) -> None:
        self.size = size
        self._values: OrderedDict[K, V] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, key: K, build: Callable[[], V]) -> V:
        """The value of ``key``, built by ``build()`` if it is not kept."""
        with self._lock:
            if key in self._values:
                self._values.move_to_end(key)
                return self._values[key]
            value = build()
            self._values[key] = value
            while len(self._values) > self.size:
                self._values.popitem(last=False)
            return value

    def __len__(self) -> int:
        return len(self._values)


_CAMERAS: BoundedCache[str, Camera] = BoundedCache(CAMERAS)


def camera_for(config: Config) -> Camera:
    """The ``Camera`` of ``config`` (shared by every config of its ``camera_key``)."""
    return _CAMERAS.get(camera_key(config), lambda: Camera(config))
