"""The tick as three public phases: sense -> decide -> advance, and the trials they give.

The golden checksums pin today's trials bit for bit across the split of the tick.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pytest

from patchsort.config import Config
from patchsort.experiments.store import checksum
from patchsort.experiments.trial import run_trial
from patchsort.simulation import SectionClock, Sensed, Simulation
from patchsort.world.bodies import RobotGeometry
from patchsort.world.protocol import World
from patchsort.world.state import WorldState

#: SHA-256 of ``{"rows", "layouts"}`` of ``run_trial`` (300 steps, 3 robots, seed 11, the
#: paper config) with Chipmunk's bounding-box tree as the broadphase (the default before
#: 2026-12-22): the paper's three recorded with the code at commit 10b049e, before the tick
#: was split into phases; the authors' later baselines at commit a40ec1f, before their
#: state-machine base, the one set of label codes and the sensor facts. The config's TOML
#: is left out of the pin so that new config fields do not move it; the metrics series and
#: the puck layouts are the trial's whole outcome.
GOLDEN_TREE = {
    "seeker": "3f631351ae60e3818464448870651f6ab09856a11f0a4fcf7d4ac03b3d0279f5",
    "proximal": "bd38b1251910cd0dcdd9dfed8c55d45093a7c47a0572af6f55aa02707a98c6fb",
    "wander": "12e8350bd125d9df4394e5acac3f0dbd646aacf3bb6618806406a1d6878d99b4",
    "bhd": "bf5824346afb030abd38f2ae8db1b2d3d12f7f9b046f520eb61551672ccb74c7",
    "probseek": "94eafe5888413f1398263c1540ff0f257733410c739fabd852b4fe1c7f9a11ef",
    "cachecons": "ff50a93835bba9ff0a6bf7d092c984af75cc6baa0bec75e616da12a4cbb3c68e",
}
#: the same trials with today's default broadphase, Chipmunk's spatial hash (the contact
#: study, docs/fidelity/physics.md), recorded at the commit that made it the default
GOLDEN = {
    "seeker": "b7197eba276fb7d7f0828d3291fb87173695ce0a8e913c44a0e1dbd7c404a92b",
    "proximal": "fa311df4c682ec2172a6da38c61866b08e2dd90c799c6ed22344161c81efe025",
    "wander": "ce501492af54fb97d4ee8c52f1c615464e020684b80d045b5cb015cea0a4fa78",
    "bhd": "5a7d88e7014ebd561c3d442b6be3e447fc94d346a99e46cff0ce79cac86823f8",
    "probseek": "e13f505dbe877068c87c22bee896bbb59027813c75e2899313c0ee64b7ec66a1",
    "cachecons": "7112b858682cdef84715eaea34da22be0519eba5bc010d504aaa71c79548b91e",
}


def _config(controller: str, robots: int = 3, **overrides: object) -> Config:
    return Config.paper().with_overrides({"controller.name": controller,
                                          "robots.count": robots, **overrides})


def _same_trial(a: Simulation, b: Simulation) -> None:
    sa, sb = a.state(), b.state()
    assert sa.step == sb.step
    for name in ("puck_xy", "robot_xy", "robot_heading"):
        assert np.array_equal(getattr(sa, name), getattr(sb, name)), name
    assert a.log == b.log
    assert a.behaviours() == b.behaviours()


@pytest.mark.parametrize("broadphase", ["hash", "tree"])
@pytest.mark.parametrize("controller", sorted(GOLDEN))
def test_trials_are_bit_identical_to_their_pinned_checksums(controller: str,
                                                            broadphase: str) -> None:
    """Today's default (the hash) and, with ``physics.broadphase = "tree"``, the trials of
    the code before the phases: the old default stays reachable bit for bit."""
    pins = GOLDEN if broadphase == "hash" else GOLDEN_TREE
    r = run_trial(_config(controller, **{"experiment.steps": 300,
                                         "physics.broadphase": broadphase}), 11).to_dict()
    assert checksum({"rows": r["rows"], "layouts": r["layouts"]}) == pins[controller]


@pytest.mark.parametrize("controller", ["seeker", "wander"])
def test_step_is_the_loop_of_its_three_phases(controller: str) -> None:
    stepped, looped = Simulation(_config(controller), 5), Simulation(_config(controller), 5)
    stepped.step(120)
    for _ in range(120):
        looped.advance(looped.decide(looped.sense(looped.wanted())))
    _same_trial(stepped, looped)
    assert stepped.frames_skipped == looped.frames_skipped


def test_sensing_every_robot_every_step_changes_nothing() -> None:
    """Rendering is pure: percepts (and label images) of robots whose controllers do not
    read them, asked every step, leave the trial as the skip-blind default runs it."""
    default, full = Simulation(_config("seeker", 3), 8), Simulation(_config("seeker", 3), 8)
    default.step(200)
    assert default.frames_skipped > 0, "the run should hold blind cycles"
    blind_given = 0
    for _ in range(200):
        wanted = set(full.wanted())
        sensed = full.sense(labels=True)
        assert all(p is not None for p in sensed.percepts)
        blind = [i for i in range(3) if i not in wanted]
        blind_given += len(blind)
        # a blind controller ignores the percept it is handed
        full.advance(full.decide(sensed))
    assert blind_given == default.frames_skipped
    assert full.frames_skipped == 0
    _same_trial(default, full)


def test_sense_renders_each_frame_once_per_state() -> None:
    sim = Simulation(_config("seeker", 3), 2)
    sim.step(3)
    calls: list[list[int] | None] = []
    render = sim.sensor.render

    def counting(state: WorldState, which: list[int] | None = None) -> np.ndarray:
        calls.append(which)
        return render(state, which)

    sim.sensor.render = counting
    first = sim.sense([2, 0])
    assert calls == [[0, 2]] and first.step == 3
    assert first.percepts[1] is None and first.percepts[0] is not None
    again = sim.sense([0])
    assert calls == [[0, 2]] and again.percepts[0] is first.percepts[0]
    every = sim.sense()
    assert calls == [[0, 2], [1]], "only the robot not seen yet is rendered"
    assert sim.last_frames == (3, (0, 1, 2))
    assert every.percepts[2] is first.percepts[2]
    sim.advance([(0.0, 0.0)] * 3)
    sim.sense([1])
    assert calls[-1] == [1] and sim.last_frames == (4, (1,))


def test_sensed_labels_are_the_rendered_frames_and_zero_for_the_others() -> None:
    sim = Simulation(_config("seeker", 3), 2)
    sim.step(2)
    sensed = sim.sense([1], labels=True)
    assert isinstance(sensed, Sensed) and sensed.labels is not None
    assert sensed.labels.shape == (3, *sim.sensor.calibration.shape)
    assert sensed.labels.dtype == np.uint8
    expected = sim.sensor.render(sim.state())  # every robot, rendered afresh
    assert np.array_equal(sensed.labels[1], expected[1])
    assert not sensed.labels[0].any() and not sensed.labels[2].any()
    assert sim.sense([0]).labels is None


def test_an_outside_policy_drives_without_the_controllers() -> None:
    """sense, own commands, advance: the world moves as commanded and the controllers'
    state and random streams stay untouched (``decide`` is never called)."""
    cfg = _config("seeker", 2, **{"layout.robots": [[-30.0, 0.0, 0.0], [30.0, 0.0, 180.0]],
                                   "layout.pucks": []})
    sim, twin = Simulation(cfg, 1), Simulation(cfg, 1)
    draws = [c.layer("escape").rng.bit_generator.state for c in sim.controllers]  # type: ignore[attr-defined]
    for _ in range(10):
        sensed = sim.sense()
        assert all(p is not None for p in sensed.percepts)
        sim.advance(np.array([[1.0, 0.0], [0.5, 0.0]]))
    twin.world.set_drive([(1.0, 0.0), (0.5, 0.0)])
    for _ in range(10 * cfg.physics.substeps):
        twin.world.step()
    assert np.array_equal(sim.state().robot_xy, twin.world.snapshot(10).robot_xy)
    assert sim.steps_done == 10 and sim.behaviours() == ["none", "none"]
    assert [c.layer("escape").rng.bit_generator.state  # type: ignore[attr-defined]
            for c in sim.controllers] == draws


def test_decide_refuses_percepts_of_another_step() -> None:
    sim = Simulation(_config("wander"), 1)
    old = sim.sense()
    sim.advance(sim.decide(old))
    with pytest.raises(ValueError, match="step 0"):
        sim.decide(old)
    with pytest.raises(IndexError, match="0..2"):
        sim.sense([3])


class RecordingWorld:
    """A stand-in engine with the ``World`` protocol's members only (delegating to the real
    one), so a trial through it shows the simulation needs nothing else of its physics."""

    def __init__(self, inner: World) -> None:
        self._inner = inner
        self.calls: dict[str, int] = {}

    def _count(self, name: str) -> None:
        self.calls[name] = self.calls.get(name, 0) + 1

    @property
    def geometry(self) -> RobotGeometry:
        self._count("geometry")
        return self._inner.geometry

    def set_drive(self, commands: np.ndarray | Sequence[tuple[float, float]]) -> None:
        self._count("set_drive")
        self._inner.set_drive(commands)

    def step(self) -> None:
        self._count("step")
        self._inner.step()

    def snapshot(self, step: int) -> WorldState:
        self._count("snapshot")
        return self._inner.snapshot(step)


def test_the_simulation_needs_only_the_world_protocol() -> None:
    plain, wrapped = Simulation(_config("seeker"), 3), Simulation(_config("seeker"), 3)
    assert isinstance(plain.world, World)
    recorder = RecordingWorld(wrapped.world)
    assert isinstance(recorder, World)
    wrapped.world = recorder
    plain.step(100)
    wrapped.step(100)
    _same_trial(plain, wrapped)
    assert plain.carrying_truth() == wrapped.carrying_truth()
    assert recorder.calls["step"] == 100 * wrapped.config.physics.substeps
    assert recorder.calls["set_drive"] == 100


def test_the_section_clock_times_the_phases() -> None:
    sim = Simulation(_config("seeker", **{"metrics.log_every": 10}), 1)
    sim.step(2)
    sim.clock = clock = SectionClock()
    sim.step(20)
    totals = clock.totals
    assert {"snapshot", "render", "vision", "behaviours", "physics", "metrics",
            "rest"} <= set(totals)
    assert all(v >= 0.0 for v in totals.values())
    clock.restart()
    assert clock.totals == {"rest": 0.0}


def _derived(camera: Any) -> tuple[float, float]:
    """The camera's own tau_match and tau_no_match (``camera.thresholds``)."""
    return (float(camera.thresholds.tau_match), float(camera.thresholds.tau_no_match))


def test_the_cameras_facts_are_derived_once_and_reach_the_controllers() -> None:
    """tau_match and tau_no_match are derived from the camera once per camera config and
    passed to the controllers; the config they read stays the user's (nothing derived is
    written into it, so a stored config.toml is what was asked for)."""
    from patchsort.camera.cache import camera_for
    from patchsort.percept import NO_FACTS
    from patchsort.simulation import controller_facts

    seeker = _config("seeker")
    facts = controller_facts(seeker)
    assert (facts.tau_match, facts.tau_no_match) == _derived(camera_for(seeker))
    assert facts.puck_area_by_range is None, "seeker counts no pucks in blobs"
    assert controller_facts(_config("seeker")) == facts
    assert camera_for(_config("seeker")) is camera_for(seeker), "derived once per camera config"
    sim = Simulation(seeker, 1)
    assert sim.config is seeker and sim.facts == facts
    assert seeker.controller.colour_back_up.tau_match is None
    cbu = sim.controllers[0].layer("colour_back_up")  # type: ignore[attr-defined]
    assert (cbu.tau_match, cbu.tau_no_match) == (facts.tau_match, facts.tau_no_match)
    wander = _config("wander")
    assert controller_facts(wander) is NO_FACTS, "a camera-free controller needs no camera"


@pytest.mark.parametrize("overrides, expected", [
    ({"controller.colour_back_up.tau_match": 0.3}, (0.3, 0.6)),  # tau_no_match = 2 tau_match
    ({"controller.colour_back_up.tau_match": 0.3,
      "controller.colour_back_up.tau_no_match": 0.5}, (0.3, 0.5)),
    ({"controller.colour_back_up.tau_no_match": 0.45}, (None, 0.45)),  # None: the camera's
])
def test_a_threshold_the_config_sets_overrides_the_cameras(
        overrides: dict[str, float], expected: tuple[float | None, float]) -> None:
    from patchsort.control.behaviours import match_thresholds
    from patchsort.simulation import controller_facts

    config = _config("proximal", **overrides)
    derived = controller_facts(_config("proximal")).tau_match
    want = (derived if expected[0] is None else expected[0], expected[1])
    sim = Simulation(config, 2)
    cbu = sim.controllers[0].layer("colour_back_up")  # type: ignore[attr-defined]
    assert (cbu.tau_match, cbu.tau_no_match) == want == match_thresholds(config, sim.facts)
    if expected[0] is not None:  # the camera's facts then hold no threshold (none derived)
        assert (sim.facts.tau_match, sim.facts.tau_no_match) == (None, None)
        assert sim.facts.hysteresis_px == 10.0, "the paper camera's pixels are its own"


def test_the_baselines_get_the_lone_puck_areas_unless_the_config_sets_them() -> None:
    """bhd, probseek and cachecons count pucks in blobs by the lone-puck area at the blob's
    range: measured from the camera and passed as a fact, unless the config gives a table
    (``area_by_range``) or a constant (``area_of_one``), which then wins."""
    from patchsort.camera.cache import camera_for
    from patchsort.camera.puck_area import RANGES
    from patchsort.simulation import controller_facts

    bhd = _config("bhd")
    facts = controller_facts(bhd)
    areas = camera_for(bhd).puck_areas[1]
    assert facts.puck_area_by_range == tuple(float(a) for a in areas)
    view = Simulation(bhd, 1).controllers[0].view  # type: ignore[attr-defined]
    assert [view._area(r) for r in RANGES] == [float(a) for a in areas]
    table = [30.0 + i for i in range(len(RANGES))]
    given = _config("bhd", **{"controller.clusters.area_by_range": table})
    assert controller_facts(given).puck_area_by_range is None
    view = Simulation(given, 1).controllers[0].view  # type: ignore[attr-defined]
    assert view._area(8.0) == 30.0 and view._area(10.0) == 32.0
    fixed = _config("bhd", **{"controller.clusters.area_of_one": 40.0})
    view = Simulation(fixed, 1).controllers[0].view  # type: ignore[attr-defined]
    assert view._area(8.0) == view._area(30.0) == 40.0
