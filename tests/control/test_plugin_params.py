"""Plugin controllers' own parameters: a ``ControllerParams`` model registered with the
controller validates its section ``[controller.<name>]`` like a built-in one, the section is
part of the config's TOML and identity, and a real entry-point plugin gets it on the command
line (one line naming the field, exit 2, for a bad value)."""

from __future__ import annotations

import importlib.metadata
import os
import subprocess
import sys
import textwrap
import tomllib
from pathlib import Path

import numpy as np
import pytest
from pydantic import Field, model_validator

import patchsort.control.registry as registry
from patchsort.cli import main
from patchsort.config import Config, ConfigError, ControllerParams
from patchsort.control.registry import controller_params, make_controller, register_controller
from patchsort.control.wander import Wander

SRC = Path(__file__).resolve().parents[2] / "src"


class DriftParams(ControllerParams):
    """The test plugin's parameters."""

    turn_probability: float = Field(0.05, ge=0, le=1, description="chance per step of a turn")
    turn_steps: int = Field(4, ge=1, description="a turn lasts 1..this steps")

    @model_validator(mode="after")
    def _long_turns_are_rare(self) -> DriftParams:
        if self.turn_steps > 20 and self.turn_probability > 0.5:
            raise ValueError("controller.drift.turn_steps must be at most 20 when "
                             "turn_probability > 0.5")
        return self


class Drift(Wander):
    """``wander`` whose turns follow the plugin's own section, not ``controller.wander``."""

    Params = DriftParams

    def __init__(self, config: Config, rng: np.random.Generator) -> None:
        super().__init__(config, rng)
        p = config.controller.plugin_params(DriftParams)
        self.params = config.controller.wander.model_copy(
            update={"turn_probability": p.turn_probability, "turn_max_steps": p.turn_steps})


def install(monkeypatch: pytest.MonkeyPatch, *eps: object) -> None:
    """Make ``eps`` the installed controller plugins and start from an empty registry
    (restored afterwards); other entry point groups (numba's) are left as they are."""
    original = importlib.metadata.entry_points

    def entry_points(**selection: str) -> object:
        if selection.get("group") == registry.ENTRY_POINT_GROUP:
            return list(eps)
        return original(**selection)

    monkeypatch.setattr(importlib.metadata, "entry_points", entry_points)
    monkeypatch.setattr(registry, "_REGISTRY", None)


@pytest.fixture
def fresh(monkeypatch: pytest.MonkeyPatch) -> None:
    """A registry of the built-ins and no installed plugin (restored afterwards)."""
    install(monkeypatch)


def drift(**overrides: object) -> Config:
    return Config.paper().with_overrides({"controller.name": "drift", **overrides})


def test_a_plugins_section_is_validated_filled_dumped_and_round_trips(fresh: None) -> None:
    register_controller("drift", Drift)  # the class's Params is its model
    assert controller_params("drift") is DriftParams
    config = drift()
    assert config.controller.plugin_params(DriftParams) == DriftParams()  # the defaults
    text = config.to_toml()
    assert "[controller.drift]\nturn_probability = 0.05\nturn_steps = 4\n" in text
    assert Config.from_toml(text) == config and Config.from_toml(text).to_toml() == text
    tuned = drift(**{"controller.drift.turn_probability": 0.5})
    assert tuned.controller.plugin_params(DriftParams).turn_probability == 0.5
    assert Config.from_toml(tuned.to_toml()) == tuned
    ctl = make_controller(tuned, np.random.default_rng(0))
    assert isinstance(ctl, Drift) and ctl.params.turn_probability == 0.5
    assert ctl.params.turn_max_steps == 4


def test_a_plugins_parameters_are_part_of_the_configs_identity(fresh: None) -> None:
    """Stored trials compare configs by their TOML: a plugin's parameter, default or not,
    is in it, so a changed value is another trial."""
    from patchsort.experiments.trial import run_trial

    register_controller("drift", Drift)
    a = run_trial(drift(**{"experiment.steps": 50, "robots.count": 1}), 3)
    b = run_trial(drift(**{"experiment.steps": 50, "robots.count": 1,
                           "controller.drift.turn_probability": 0.9}), 3)
    assert "[controller.drift]" in a.config_toml and a.config_toml != b.config_toml
    assert Config.from_toml(a.config_toml).controller.plugin_params(DriftParams) == DriftParams()


def test_a_stored_trial_of_a_plugin_is_checked_against_its_filled_section(fresh: None
                                                                         ) -> None:
    """``patchsort verify`` judges a stored config by its values against the experiment's
    base with the task's grid values: a base of another controller holds no section of the
    plugin a grid selects, so the section validation adds is expected, and a changed value
    in it is still found."""
    from patchsort.experiments.grid import Axis, ExperimentSpec
    from patchsort.experiments.integrity import config_problem
    from patchsort.experiments.store import flatten

    register_controller("drift", Drift)
    base = Config.paper().with_overrides({"controller.name": "wander"})
    spec = ExperimentSpec(base.to_toml(), (Axis("controller.name", ("wander", "drift")),), 1)
    task = next(t for t in spec.tasks() if t.params[0] == ("controller", "drift"))
    assert "[controller.drift]" in task.config_toml and "[controller.drift]" not in base.to_toml()
    want = flatten(tomllib.loads(spec.base_toml))
    other_version = "# written by another version of patchsort\n" + task.config_toml
    assert config_problem(other_version, task, spec, want) is None
    changed = other_version.replace("turn_steps = 4", "turn_steps = 5")
    assert config_problem(changed, task, spec, want) == (
        "config differs from the experiment's (controller.drift.turn_steps: stored 5, "
        "expected 4)")


def test_a_section_given_before_the_controller_is_selected_is_kept(fresh: None) -> None:
    """``--set controller.drift.x=...`` works before or after ``--controller drift``: the
    section opens with its defaults; a section of a controller not selected stays too."""
    register_controller("drift", Drift)
    seeker = Config.paper().with_overrides({"controller.drift.turn_steps": 9})
    assert seeker.controller.name == "seeker"
    assert seeker.controller.plugin_params(DriftParams, "drift").turn_steps == 9
    assert seeker.with_overrides({"controller.name": "drift"}).controller.plugin_params(
        DriftParams).turn_steps == 9


@pytest.mark.parametrize("text, says", [
    ("[controller.drift]\nturn_probability = 2.0\n",
     "config: controller.drift.turn_probability: Input should be less than or equal to 1 "
     "(got 2.0)"),
    ("[controller.drift]\nturn_steps = 'four'\n",
     "config: controller.drift.turn_steps: Input should be a valid integer"),
    ("[controller.drift]\nturn_probability = inf\n",
     "config: controller.drift.turn_probability: Input should be a finite number"),
    ("[controller.drift]\nturn_probability = 1e-300\n",
     "config: controller.drift.turn_probability: must be 0 or of size"),
    ("[controller.drift]\nturns = 3\n", "config: controller.drift.turns: unknown field"),
    ("[controller.drift]\nturn_probability = 0.9\nturn_steps = 30\n",
     "config: controller.drift: controller.drift.turn_steps must be at most 20"),
    ("[controller]\ndrift = 3\n", "config: controller.drift: Input should be a valid "
     "dictionary or instance of DriftParams"),
])
def test_a_bad_plugin_value_is_one_line_naming_the_field(fresh: None, text: str,
                                                         says: str) -> None:
    register_controller("drift", Drift)
    with pytest.raises(ConfigError) as err:
        Config.from_toml('[controller]\nname = "drift"\n' + text.replace("[controller]\n", ""))
    assert str(err.value).startswith(says) and "\n" not in str(err.value)


def test_unknown_sections_are_still_refused(fresh: None) -> None:
    register_controller("plain", Wander)  # registered, but declares no parameters
    for name in ("nope", "plain", "seeker"):
        with pytest.raises(ConfigError, match=rf"^config: controller\.{name}: unknown field$"):
            Config.from_toml(f"[controller.{name}]\nx = 1\n")
    with pytest.raises(ConfigError, match=r"controller.straight_forwrd: unknown field"):
        Config.from_toml("[controller]\nstraight_forwrd = 1.0\n")
    with pytest.raises(ConfigError, match="controller.nope: no such config section"):
        Config.paper().with_overrides({"controller.nope.x": 1})
    with pytest.raises(ConfigError, match=r"controller.bhd.backup_steps: Input should be "):
        Config.from_toml("[controller.bhd]\nbackup_steps = -1\n")  # built-ins: typed


def test_parameters_that_cannot_be_a_section_are_refused_at_registration(fresh: None
                                                                        ) -> None:
    class Required(ControllerParams):
        speed: float = Field(gt=0)

    with pytest.raises(TypeError, match="'bad': Params is .*not a subclass of "
                                        "patchsort.config.ControllerParams"):
        register_controller("bad", Wander, params=dict)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"\[controller.bhd\] is a built-in section"):
        register_controller("bhd", Drift, replace=True)
    with pytest.raises(ValueError, match="plain TOML key"):
        register_controller("drift.v2", Drift)
    with pytest.raises(ValueError, match="'speed' has no default"):
        register_controller("needs-speed", Wander, params=Required)


def test_a_config_validated_before_the_registration_is_told_so(fresh: None) -> None:
    early = Config.paper().with_overrides({"controller.name": "late"})
    register_controller("late", Drift)
    with pytest.raises(ConfigError, match="controller.late: not in this config; register"):
        make_controller(early, np.random.default_rng(0))
    again = early.with_overrides({})
    assert again.controller.plugin_params(DriftParams) == DriftParams()


class _EntryPoint:
    """An installed package's entry point (``load`` imports its value)."""

    def __init__(self, name: str, target: object = None,
                 error: Exception | None = None) -> None:
        self.name, self.value, self.target, self.error = name, f"pkg:{name}", target, error

    def load(self) -> object:
        if self.error is not None:
            raise self.error
        return self.target


def test_a_plugin_that_fails_to_load_fails_the_section_that_names_it(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """A section of a broken plugin is one line naming the section and the plugin; a broken
    plugin merely selected fails when its controller is built, as before; a plugin whose
    ``Params`` is no model fails its lookup."""
    eps = [_EntryPoint("broken", error=ModuleNotFoundError("no_such_pkg")),
           _EntryPoint("odd", type("Odd", (Wander,), {"Params": int}))]
    install(monkeypatch, *eps)
    with pytest.raises(ConfigError, match=r"^config: controller.broken: 'broken': plugin "
                       r"'pkg:broken' .*failed to load: ModuleNotFoundError: no_such_pkg$"):
        Config.from_toml("[controller.broken]\nx = 1\n")
    selected = Config.paper().with_overrides({"controller.name": "broken"})
    with pytest.raises(ConfigError, match="controller.name: 'broken': .*failed to load"):
        make_controller(selected, np.random.default_rng(0))
    with pytest.raises(ConfigError, match="'odd': plugin 'pkg:odd' .*Params is <class 'int'>"):
        controller_params("odd")


# ---- a real entry point, on the command line -------------------------------------------

PLUGIN = '''
from pydantic import Field

from patchsort.config import ControllerParams
from patchsort.control.wander import Wander


class DriftParams(ControllerParams):
    turn_probability: float = Field(0.05, ge=0, le=1, description="chance per step of a turn")


class Drift(Wander):
    Params = DriftParams

    def __init__(self, config, rng):
        super().__init__(config, rng)
        p = config.controller.plugin_params(DriftParams)
        self.params = config.controller.wander.model_copy(
            update={"turn_probability": p.turn_probability})
'''


@pytest.fixture
def installed(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A package installed the way pip leaves one (a module and its .dist-info with an
    entry point ``drift-ep`` in ``patchsort.controllers``) in a folder put on sys.path, and
    a registry that finds it afresh."""
    site = tmp_path / "site"
    info = site / "drift_plugin-0.1.dist-info"
    info.mkdir(parents=True)
    (site / "drift_plugin.py").write_text(textwrap.dedent(PLUGIN))
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: drift-plugin\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(
        "[patchsort.controllers]\ndrift-ep = drift_plugin:Drift\n")
    monkeypatch.syspath_prepend(str(site))
    monkeypatch.delitem(sys.modules, "drift_plugin", raising=False)
    monkeypatch.setattr(registry, "_REGISTRY", None)
    return site


def test_an_installed_plugins_bad_value_is_one_line_and_exit_2(installed: Path,
                                                               tmp_path: Path) -> None:
    """In a fresh process, as a user runs it: the package's import installs the lookup
    before the flags are validated."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(installed), str(SRC)])}
    argv = [sys.executable, "-m", "patchsort.cli", "run", "--controller", "drift-ep",
            "--set", "controller.drift-ep.turn_probability=2", "--steps", "5",
            "--out", str(tmp_path / "out")]
    done = subprocess.run(argv, capture_output=True, text=True, env=env, timeout=300)
    assert done.returncode == 2, done.stderr
    assert done.stderr.splitlines() == ["error: flags: controller.drift-ep.turn_probability: "
                                        "Input should be less than or equal to 1 (got 2)"]


def test_an_installed_plugins_parameters_run_and_are_stored(installed: Path, tmp_path: Path,
                                                            capsys: pytest.CaptureFixture[str]
                                                            ) -> None:
    out = tmp_path / "out"
    argv = ["run", "--robots", "2", "--steps", "30", "--seed", "4", "--controller",
            "drift-ep", "--set", "controller.drift-ep.turn_probability=0.5", "--out", str(out)]
    assert main(argv) == 0
    text = (out / "config.toml").read_text()
    assert "[controller.drift-ep]\nturn_probability = 0.5\n" in text
    stored = Config.load(out / "config.toml")
    assert stored.to_toml() == text
    again = tmp_path / "again"
    assert main(["run", "--config", str(out / "config.toml"), "--out", str(again)]) == 0
    for name in ("metrics.csv", "final_state.json"):
        assert (again / name).read_bytes() == (out / name).read_bytes(), name
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("turn_probability = 0.5", "turn_probability = -1"))
    capsys.readouterr()
    assert main(["run", "--config", str(bad), "--out", str(tmp_path / "no")]) == 2
    err = capsys.readouterr().err
    assert err.splitlines() == [f"error: {bad}: controller.drift-ep.turn_probability: Input "
                                "should be greater than or equal to 0 (got -1)"]
