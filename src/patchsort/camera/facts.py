"""The camera's facts for the controllers: what ``SensorFacts`` holds, derived once per camera.

Constants of the controllers that follow from the camera model rather than from the user:
colour_back_up's thresholds (``thresholds``: the paper's rule on BZ), the baselines'
lone-puck blob areas by range (``puck_area``) and colour-seek's hysteresis in this camera's
pixels (``zones.angular_scale``). They are derived here, once per camera config
(from the camera's one cache, ``camera.cache.camera_for``), and handed to the
controllers as a ``SensorFacts``; the config is never written to, so what a trial stores is
what the user gave, and a value the user gives (``controller.colour_back_up.tau_match``,
``controller.clusters.area_by_range``) is applied by the controller over the fact.

DESIGN: facts, not config fields. The simulation once wrote the derived values into a copy
of the config for the controllers to read; a config then held values the user never gave,
in fields meant for the user, and a plugin reading the config could not tell the two apart.
A typed ``SensorFacts`` (``percept.py``, the floor control reads from) keeps the user's config
as given and names what the camera decided; control/ still never imports the camera.
"""

from __future__ import annotations

from patchsort.camera.cache import camera_for
from patchsort.config import Config
from patchsort.percept import SensorFacts


def sensor_facts(config: Config, *, thresholds: bool = True,
                 puck_area: bool = True) -> SensorFacts:
    """The facts of ``config``'s camera (each derived once per camera config, in its
    ``Camera``).

    Args:
        config: the trial's config; only its camera, robot, pucks, table and zone settings
            matter (``camera.cache.camera_key``).
        thresholds: derive tau_match and tau_no_match (seconds on a new camera).
        puck_area: measure the lone-puck areas by range (renders a puck at 33 x 9 places).

    Raises:
        ConfigError: BZ images no floor near the robot, so no threshold can be derived
            (``camera.thresholds.check_bz_floor``).
    """
    camera = camera_for(config)
    tau_match: float | None = None
    tau_no_match: float | None = None
    areas: tuple[float, ...] | None = None
    if thresholds:
        t = camera.thresholds
        tau_match, tau_no_match = float(t.tau_match), float(t.tau_no_match)
    if puck_area:
        areas = tuple(float(a) for a in camera.puck_areas[1])
    return SensorFacts(tau_match, tau_no_match, areas, camera.calibration.hysteresis_px)
