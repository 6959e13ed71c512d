"""``camera_for``: one bounded cache of ``Camera`` objects, a camera config's derived objects."""

from __future__ import annotations

import pytest

from patchsort.camera.cache import BoundedCache, camera_for, camera_key
from patchsort.camera.sensor import Sensor
from patchsort.config import Config
from patchsort.control.behaviours import match_thresholds
from patchsort.simulation import controller_facts


def test_the_cache_keeps_the_most_recently_used_values_only() -> None:
    built: list[int] = []

    def build(k: int) -> str:
        built.append(k)
        return f"v{k}"

    cache: BoundedCache[int, str] = BoundedCache(2)
    assert cache.get(1, lambda: build(1)) == "v1"
    assert cache.get(2, lambda: build(2)) == "v2"
    assert cache.get(1, lambda: build(1)) == "v1"  # kept, and now the most recent
    cache.get(3, lambda: build(3))  # drops 2, the least recently used
    assert len(cache) == 2 and built == [1, 2, 3]
    cache.get(1, lambda: build(1))
    cache.get(2, lambda: build(2))
    assert built == [1, 2, 3, 2]


def test_configs_of_one_camera_share_one_camera_and_its_objects() -> None:
    a = Config.paper()
    b = a.with_overrides({"controller.name": "proximal", "metrics.log_every": 7})
    assert camera_key(a) == camera_key(b)
    camera = camera_for(a)
    assert camera_for(b) is camera
    assert camera.calibration is camera.calibration  # built once
    assert Sensor(b).calibration is camera.calibration
    assert Sensor(b).tables is camera.render_tables


@pytest.mark.parametrize("override", [{"camera.width": 80, "camera.height": 60},
                                      {"pucks.diameter": 5.0},
                                      {"controller.vfh.map_forward": 20.0}])
def test_anything_a_derived_object_reads_is_in_the_key(override: dict[str, object]) -> None:
    """The local map's window is in it too: the map tables are cached on the camera."""
    a = Config.paper()
    assert camera_key(a.with_overrides(override)) != camera_key(a)


def test_a_camera_of_another_map_window_has_its_own_map_tables() -> None:
    a = Config.paper()
    b = a.with_overrides({"controller.vfh.map_forward": 20.0})
    short, full = camera_for(b).map_tables, camera_for(a).map_tables
    assert short.grid.n_forward < full.grid.n_forward
    assert Sensor(a, local_map=True).map_tables is full


def test_thresholds_derive_only_when_the_config_leaves_them_open() -> None:
    cfg = Config.paper().with_overrides({"controller.colour_back_up.tau_match": 0.3})
    facts = controller_facts(cfg)
    assert facts.tau_match is None  # the derivation (seconds) did not run
    assert match_thresholds(cfg, facts) == (0.3, 0.6)
