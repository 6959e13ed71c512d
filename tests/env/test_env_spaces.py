"""What the env hands out: observations of every mode, the percept vector's slots and
bounds, rewards, the top view, render modes on a headless machine, bad arguments."""

from __future__ import annotations

import doctest
import importlib
import math
from importlib.metadata import entry_points

import numpy as np
import pytest

pytest.importorskip("pettingzoo")

import gymnasium  # noqa: E402

from patchsort.camera.cache import camera_for  # noqa: E402
from patchsort.camera.look import robot_poses, surfaces  # noqa: E402
from patchsort.camera.sensor import Sensor  # noqa: E402
from patchsort.config import ConfigError  # noqa: E402
from patchsort.draw.camera import photo_view  # noqa: E402
from patchsort.draw.palette import photo_palette  # noqa: E402
from patchsort.draw.world import draw_world  # noqa: E402
from patchsort.env import ENV_ID, parallel_env  # noqa: E402
from patchsort.env.observations import percept_slots  # noqa: E402
from patchsort.labels import OWN_BODY, PUCK_SIDE  # noqa: E402
from patchsort.layouts import layout_overrides  # noqa: E402
from patchsort.metrics import sorting_metrics  # noqa: E402
from tests.env.env_helpers import light_config  # noqa: E402


def drive(env, steps: int, seed: int = 0):  # type: ignore[no-untyped-def]
    """Random actions for ``steps`` steps; yields what each step returned."""
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        yield env.step({a: rng.uniform(-1, 1, 2) for a in env.agents})


def test_percept_vector_holds_the_percept_slot_by_slot() -> None:
    config = light_config()
    env = parallel_env(config=config, n_blobs=3, max_cycles=1000)
    colours = config.pucks.colours
    slots = percept_slots(colours, 3)
    assert env.observation_space("robot_0").shape == (len(slots),)
    obs, infos = env.reset(seed=5)
    checked_blobs = 0
    for obs, _, _, _, infos in drive(env, 25):
        for agent, vec in obs.items():
            p = infos[agent]["percept"]
            got = dict(zip(slots, vec.tolist(), strict=True))
            assert [got[f"bz_{c}"] for c in colours] == pytest.approx(list(p.bz))
            assert got["wall_left"] == p.wall_left and got["robot_right"] == p.robot_right
            assert got["robot_fraction"] == pytest.approx(p.robot_fraction)
            assert [got[f"carrying_{c}"] for c in colours] == \
                [float(p.carrying == k) for k in range(len(colours))]
            largest = sorted(p.blobs, key=lambda b: -b.area)[:3]
            for j, b in enumerate(largest):
                assert got[f"blob{j}_{colours[b.colour]}"] == 1.0
                assert got[f"blob{j}_area"] == pytest.approx(b.area, rel=1e-6)
                if math.isfinite(b.bearing):
                    assert got[f"blob{j}_bearing"] == pytest.approx(b.bearing, abs=1e-6)
                checked_blobs += 1
            for j in range(len(largest), 3):
                assert got[f"blob{j}_area"] == 0.0
    assert checked_blobs > 0


def test_percept_bounds_are_the_cameras_and_hold() -> None:
    config = light_config()
    cal = camera_for(config).calibration
    env = parallel_env(config=config, robots=3, max_cycles=1000)
    space = env.observation_space("robot_0")
    slots = percept_slots(config.pucks.colours, 4)
    high = dict(zip(slots, space.high.tolist(), strict=True))
    assert high["wall_left"] == len(cal.wall_left) and high["robot_left"] == len(cal.robot_left)
    # a blob's range is bounded by the table (its far end seen past a puck's top), its area
    # by the floor the pixels within that range image, not by the pixels near the horizon
    assert high["blob0_range"] == pytest.approx(177.0 * 8.24 / (8.24 - 0.6))
    near = cal.ground_distance <= high["blob0_range"]
    assert high["blob0_area"] == pytest.approx(cal.ground_area[near].sum(), rel=1e-6)
    assert high["blob0_area"] < cal.ground_area.sum() / 10
    env.reset(seed=1)
    for obs, *_ in drive(env, 30):
        assert all(space.contains(v) for v in obs.values())


def test_image_observations_are_the_robots_label_images_and_their_photo_view() -> None:
    """``labels`` is the label image; ``rgb`` its photo-like view, the viewer's camera
    panel (``draw.camera.photo_view``): pixel for pixel the label image's colours but where
    a photo shows more (puck sides, the own gripper, the cream table and black rim)."""
    config = light_config()
    env = parallel_env(config=config, obs=("rgb", "labels"), max_cycles=1000)
    env.reset(seed=2)
    obs = [step[0] for step in drive(env, 3)][-1]
    state = env.simulation.state()
    labels = Sensor(config).render(state)  # an independent render
    camera = camera_for(config)
    surface = surfaces(camera.render_tables, camera.masked_surfaces, labels,
                       robot_poses(state, list(range(len(labels)))), state.puck_xy,
                       state.puck_colour)
    photo = photo_palette(config.pucks.colours)
    for i, agent in enumerate(env.possible_agents):
        assert np.array_equal(obs[agent]["labels"], labels[i])
        assert np.array_equal(obs[agent]["rgb"], photo[surface[i]])
        assert np.array_equal(obs[agent]["rgb"], photo_view(camera, labels[i][None], state,
                                                            [i])[0])
        assert env.observation_space(agent).contains(obs[agent])
    assert (surface == PUCK_SIDE).any() and (surface == OWN_BODY).any()
    # away from what a photo shows more, the picture is a recolouring of the label image
    plain = surface < PUCK_SIDE - 2
    assert np.array_equal(surface[plain], labels[plain])


def test_completion_and_cluster_rewards_add_up_to_the_change_of_the_metrics() -> None:
    # two robots driving straight through two of the sorted layout's clusters
    layout = layout_overrides("sorted")
    layout["layout.robots"] = [[-75.0, -14.5, 0.0], [25.0, 30.5, 180.0]]
    config = light_config(**layout)
    for name in ("completion_delta", "clusters"):
        env = parallel_env(config=config, reward=name, max_cycles=1000)
        env.reset(seed=3)
        start = env.simulation.state()
        total, changed = 0.0, 0
        for _ in range(60):
            _, rewards, *_ = env.step({a: np.array([1.0, 0.0]) for a in env.agents})
            assert len(set(rewards.values())) == 1  # the same for every agent
            total += rewards["robot_0"]
            changed += rewards["robot_0"] != 0.0
        a = sorting_metrics(start.puck_xy, start.puck_colour, config)
        st = env.simulation.state()
        b = sorting_metrics(st.puck_xy, st.puck_colour, config)
        change = ((b.completion - a.completion) / 100 if name == "completion_delta"
                  else a.n_clusters - b.n_clusters)
        assert changed > 0 and total == pytest.approx(change, abs=1e-9) and change < 0


def test_a_callable_reward_gives_one_value_per_agent() -> None:
    def ahead(previous, current):  # type: ignore[no-untyped-def]
        return (current.robot_xy[:, 0] - previous.robot_xy[:, 0]).tolist()

    env = parallel_env(config=light_config(), reward=ahead, max_cycles=1000)
    env.reset(seed=0)
    before = env.simulation.state().robot_xy[:, 0].copy()
    _, rewards, *_ = env.step({a: np.array([1.0, 0.0]) for a in env.agents})
    moved = env.simulation.state().robot_xy[:, 0] - before
    assert list(rewards.values()) == pytest.approx(moved.tolist())


def test_state_is_the_top_view_of_the_table() -> None:
    config = light_config()
    env = parallel_env(config=config, state_scale=1.5, max_cycles=1000)
    env.reset(seed=0)
    top = env.state()
    assert env.state_space.contains(top)
    expected = draw_world(env.simulation.state(), config, scale=1.5, label_robots=False)
    assert np.array_equal(top, expected)


def test_rgb_array_is_the_viewers_frame() -> None:
    from patchsort.draw.frame import compose_frame

    env = parallel_env(config=light_config(), render_mode="rgb_array", max_cycles=1000)
    env.reset(seed=0)
    assert np.array_equal(env.render(), compose_frame(env.simulation, 0))


def test_human_mode_on_a_headless_machine_warns_and_runs(monkeypatch: pytest.MonkeyPatch
                                                         ) -> None:
    for name in ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER"):
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setattr("sys.platform", "linux")
    env = parallel_env(config=light_config(), render_mode="human", max_cycles=1000)
    with pytest.warns(UserWarning, match="no display"):
        env.reset(seed=0)
    for _ in drive(env, 2):  # warned once; stepping goes on
        pass
    assert env.render() is None
    env.close()


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"obs": "depth"}, "obs: 'depth' is not an observation mode"),
    ({"reward": "speed"}, "reward: 'speed' is not a reward"),
    ({"render_mode": "ansi"}, "render_mode: 'ansi' is not a render mode"),
    ({"max_cycles": 0}, "max_cycles"),
    ({"robots": 0}, "robots.count"),
    ({"controller": "nobody"}, "controller.name"),
    ({"**": {"camera.width": -5}}, "camera.width"),
])
def test_bad_arguments_are_one_line_naming_them(kwargs: dict, message: str) -> None:
    kwargs = kwargs.get("**", kwargs)
    with pytest.raises((ValueError, ConfigError)) as err:
        parallel_env(**kwargs)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_overrides_in_every_form_reach_the_config() -> None:
    forms = [{"overrides": {"camera.width": 80, "camera.height": 60}},
             {"overrides": ["camera.width=80", "camera.height=60"]},
             {"**": {"camera.width": 80, "camera.height": 60}}]
    for kwargs in forms:
        env = parallel_env(robots=2, controller="proximal", **kwargs.get("**", kwargs))
        c = env.config
        assert (c.camera.width, c.camera.height, c.robots.count, c.controller.name) == \
            (80, 60, 2, "proximal")
        assert env.observation_space("robot_1").shape[0] == len(
            percept_slots(c.pucks.colours, 4))


def test_unknown_keyword_is_refused() -> None:
    with pytest.raises(TypeError, match="dotted"):
        parallel_env(robot=3)


def test_gymnasium_finds_the_env_by_id_and_by_module_prefix() -> None:
    env = gymnasium.make("patchsort.env:" + ENV_ID, config=light_config(), max_cycles=3)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    hooks = [ep for ep in entry_points(group="gymnasium.envs") if ep.name == "patchsort"]
    assert len(hooks) == 1
    gymnasium.registry.pop(ENV_ID)
    hooks[0].load()()  # what Gymnasium before 1.0 calls at import
    assert ENV_ID in gymnasium.registry


@pytest.mark.parametrize("module", ["patchsort.env.parallel", "patchsort.env.single",
                                    "patchsort.env.policy"])
def test_the_docstring_examples_run(module: str) -> None:
    failed, tried = doctest.testmod(importlib.import_module(module))
    assert tried > 0 and failed == 0


def test_colour_view_is_the_palette_row_of_every_label() -> None:
    """``draw.palette.colour_view`` (numpy's take, which the viewer's plain panel and
    snapshot's view_<i>.png use) gives the bytes of plain fancy indexing, for single
    frames and stacks, every code 0-255."""
    from patchsort.draw.palette import colour_view, label_palette

    pal = label_palette(("red", "green", "pink"))
    rng = np.random.default_rng(3)
    for shape in [(120, 160), (3, 60, 80), (256,)]:
        labels = rng.integers(0, 256, shape).astype(np.uint8)
        got = colour_view(labels, pal)
        assert got.dtype == np.uint8 and np.array_equal(got, pal[labels])
