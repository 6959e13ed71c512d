"""The evolved controller: its features, its network, its genome files, and ``evolved:PATH``
as a controller name in a Simulation, the env and the command line."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from control_helpers import blob, config, percept

from patchsort.cli import main
from patchsort.config import ConfigError
from patchsort.control.evolved import (
    Genome,
    NeuralController,
    feature_names,
    features,
    genome_length,
    load_genome,
    n_features,
)
from patchsort.control.registry import controller_names, make_controller
from patchsort.simulation import Simulation

RNG = np.random.default_rng(0)


def genome(hidden: int = 4, seed: int = 1, scale: float = 1.0) -> Genome:
    n = genome_length(3, hidden)
    return Genome(3, hidden, np.random.default_rng(seed).normal(size=n) * scale,
                  {"note": "test"})


def rich_percept():  # noqa: ANN201 - a test fixture's percept
    return percept((0.1, 0.0, 0.3), wall_left=5, wall_right=0, robot_left=200,
                   robot_right=20, robot_fraction=0.25, carrying=2,
                   blobs=(blob(0, area=10.0, bearing=0.5), blob(0, area=40.0, bearing=-1.0),
                          blob(1, area=500.0, bearing=2.0, near_robot=True),
                          blob(2, area=5.0, bearing=math.nan),
                          blob(2, area=3.0, bearing=3.0)))


def test_features_have_their_names_and_stay_in_range() -> None:
    x = features(rich_percept(), 3)
    names = feature_names(3)
    assert len(x) == len(names) == n_features(3) == 19
    f = dict(zip(names, x, strict=True))
    assert (f["bz_0"], f["bz_1"], f["bz_2"]) == (0.1, 0.0, 0.3)
    assert f["wall_left"] == 5 / 25 and f["wall_right"] == 0.0
    assert 0.9 < f["robot_left"] < 1.0  # a full zone saturates
    assert (f["carrying_0"], f["carrying_1"], f["carrying_2"]) == (0.0, 0.0, 1.0)
    # the largest red blob, not the first; the green one next to a robot is left out
    assert f["largest_0_bearing"] == pytest.approx(-1.0 / math.pi)
    assert f["largest_0_area"] > 0.5 and f["largest_1_area"] == 0.0
    # the pink blob without a ground point (NaN bearing) is left out
    assert f["largest_2_bearing"] == pytest.approx(3.0 / math.pi)
    assert f["smallest_bearing"] == pytest.approx(3.0 / math.pi)
    assert np.all(np.abs(x) <= 1.0)
    empty = features(percept(), 3)
    assert not empty.any()  # nothing seen, not carrying: all zero


@pytest.mark.parametrize("hidden", [0, 1, 4])
def test_commands_are_in_range_and_depend_on_the_percept(hidden: int) -> None:
    cfg = config()
    ctl = NeuralController(cfg, RNG, genome(hidden, scale=3.0))
    assert len(ctl.genome.weights) == genome_length(3, hidden)
    commands = {ctl.act(p) for p in (percept(), rich_percept(), percept(carrying=0))}
    assert len(commands) == 3
    for fwd, turn in commands:
        assert -1.0 <= fwd <= 1.0 and -1.0 <= turn <= 1.0
    assert ctl.behaviour == "evolved" and ctl.needs_percept


def test_zero_genome_stands_still() -> None:
    ctl = NeuralController(config(), RNG, Genome(3, 4, np.zeros(genome_length(3, 4))))
    assert ctl.act(rich_percept()) == (0.0, 0.0)


def test_genome_file_round_trips_to_the_same_commands(tmp_path: Path) -> None:
    g = genome(4)
    path = tmp_path / "g.json"
    g.save(path)
    back = load_genome(path)
    assert back.weights.tobytes() == g.weights.tobytes()
    assert (back.hidden, back.n_colours, back.provenance) == (4, 3, {"note": "test"})
    a, b = NeuralController(config(), RNG, g), NeuralController(config(), RNG, back)
    xs = np.random.default_rng(5).uniform(-1, 1, size=(50, n_features(3)))
    assert [a.command(x) for x in xs] == [b.command(x) for x in xs]


@pytest.mark.parametrize(("content", "message"), [
    ("not json", "not a genome file (not JSON"),
    ('{"format": "other"}', "not a genome file"),
    ('{"format": "patchsort-genome/1", "n_colours": 3, "hidden": 4, "weights": [1, 2]}',
     "the genome has 2 weights; 3 colours and 4 hidden units need 90"),
    ('{"format": "patchsort-genome/1", "n_colours": 3, "hidden": -1, "weights": []}',
     "hidden is -1"),
    ('{"format": "patchsort-genome/1", "n_colours": 3, "hidden": 0, "weights": "x"}',
     "weights is not a list of numbers"),
])
def test_bad_genome_files_are_one_clear_error(tmp_path: Path, content: str,
                                               message: str) -> None:
    path = tmp_path / "bad.json"
    path.write_text(content)
    with pytest.raises(ConfigError, match="^controller.name: evolved:") as err:
        load_genome(path)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_genome_of_other_colours_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "g.json"
    Genome(2, 0, np.zeros(genome_length(2, 0))).save(path)
    cfg = config(**{"controller.name": f"evolved:{path}"})
    with pytest.raises(ConfigError, match="reads 2 puck colours; this config has 3"):
        make_controller(cfg, RNG)


def test_evolved_needs_a_genome_and_is_not_listed() -> None:
    assert "evolved" not in controller_names()  # "every controller" never picks it
    with pytest.raises(ConfigError, match=r"controller.evolved.weights: the genome has 0"):
        make_controller(config(**{"controller.name": "evolved"}), RNG)


def test_evolved_path_runs_in_a_simulation_as_the_config_section_does(tmp_path: Path) -> None:
    g = genome(4, scale=2.0)
    path = tmp_path / "g.json"
    g.save(path)
    small = {"robots.count": 2, "experiment.steps": 60}
    by_file = config(**small, **{"controller.name": f"evolved:{path}"})
    by_section = config(**small, **{"controller.name": "evolved",
                                    "controller.evolved.weights": list(g.weights)})
    runs = []
    for cfg in (by_file, by_file, by_section):
        sim = Simulation(cfg, seed=3)
        start = sim.state().robot_xy.copy()
        sim.step(60)
        st = sim.state()
        assert np.abs(st.robot_xy - start).max() > 5.0  # the genome drives the robots
        runs.append(st.robot_xy.tobytes() + st.robot_heading.tobytes() + st.puck_xy.tobytes())
    assert runs[0] == runs[1] == runs[2]
    assert Simulation(by_file, seed=3).behaviours() == ["evolved", "evolved"]


def test_env_others_take_an_evolved_path(tmp_path: Path) -> None:
    pytest.importorskip("gymnasium")
    import gymnasium

    import patchsort.env  # noqa: F401 - registers the env

    path = tmp_path / "g.json"
    genome(4).save(path)
    env = gymnasium.make("patchsort/PatchSort-v0", robots=2, others=f"evolved:{path}",
                         max_cycles=3)
    env.reset(seed=1)
    for _ in range(3):
        env.step(env.action_space.sample())
    with pytest.raises(ConfigError, match="no such genome file"):
        gymnasium.make("patchsort/PatchSort-v0", robots=2,
                       others=f"evolved:{tmp_path / 'missing.json'}")


def test_cli_run_takes_an_evolved_path(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                       ) -> None:
    path = tmp_path / "g.json"
    genome(4).save(path)
    out = tmp_path / "run"
    assert main(["run", "--controller", f"evolved:{path}", "--robots", "2", "--steps", "50",
                 "--out", str(out), "--quiet"]) == 0
    assert "step 50: completion" in capsys.readouterr().out
    assert f'name = "evolved:{path}"' in (out / "config.toml").read_text()
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"format": "patchsort-genome/1", "n_colours": 3, "hidden": 4,
                               "weights": [0.5]}))
    assert main(["run", "--controller", f"evolved:{bad}", "--robots", "2", "--steps", "5",
                 "--out", str(tmp_path / "bad_run"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err == (f"error: controller.name: evolved:{bad}: the genome has 1 weights; "
                   "3 colours and 4 hidden units need 90\n")
    assert not (tmp_path / "bad_run").exists()


def test_compare_takes_controllers_named_by_files(tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    """``--controllers`` takes ``evolved:PATH`` and ``sb3:PATH`` as controller names (the
    learned controllers' route into a comparison): a file name is checked by loading it,
    so a missing policy is one line about that file, not "not a registered controller"."""
    from patchsort.experiments.grid import Axis, check_axes

    path = tmp_path / "g.json"
    genome(4).save(path)
    base = config()
    check_axes(base, [Axis("controller.name", ("seeker", f"evolved:{path}"))],
               {"controller.name": "--controllers"})
    missing = tmp_path / "nope.zip"
    assert main(["compare", "--controllers", f"seeker,sb3:{missing}", "--robots", "2",
                 "--seeds", "1", "--steps", "10", "--out", str(tmp_path / "cmp"),
                 "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: --controllers: 'sb3:{missing}': no such file")
    assert err.count("\n") == 1
    assert "not a registered controller" not in err
    assert not (tmp_path / "cmp").exists()
