"""Fuzzing the command line (issue 14): every config field with values of the right type and
of wrong types, malformed TOML files and malformed ``--grid`` specs.

Each case gives either a clean 5-step run or one line on stderr with exit 2: never a
traceback, never a partial output folder. The default suite draws a few dozen examples per
test (the ``default`` profile below); the slow variants draw many more. A failing draw found
once stays as an ``@example``.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st

from patchsort.config import Config, ConfigError, parse_value
from patchsort.simulation import Simulation
from tests.fuzz_helpers import (
    check_clean_or_refused,
    config_fields,
    explain,
    run_cli,
    toml_value,
)
from tests.fuzz_strategies import grid_spec, in_range, set_value, toml_file

FIELDS = config_fields()
RUN = ["run", "--steps", "5", "--quiet"]
#: the controller of a fuzzed run: mostly camera-free (a seeker derives its thresholds from
#: every new camera, seconds each), often the paper's, so BZ and thresholds are fuzzed too
CONTROLLERS = st.sampled_from(["wander", "seeker", "wander", "proximal"])
_FUZZ = dict(deadline=None, derandomize=True, database=None,
             suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
DEFAULT = settings(max_examples=60, **_FUZZ)  # type: ignore[arg-type]
SLOW = settings(max_examples=1500, **_FUZZ)  # type: ignore[arg-type]


@pytest.fixture(scope="module", autouse=True)
def warm() -> None:
    """One run before the fuzzing, outside its time limits: the first run loads the
    compiled kernels (seconds; much longer on a busy machine)."""
    with tempfile.TemporaryDirectory() as tmp:
        o = run_cli([*RUN, "--controller", "seeker", "--out", str(Path(tmp) / "out")],
                    seconds=1800)
        assert o.status == 0, explain(o)


def _run_set(dotted: str, text: str, controller: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out"
        o = run_cli([*RUN, "--controller", controller, "--set", f"{dotted}={text}",
                     "--out", str(out)])
        check_clean_or_refused(o, out)


@st.composite
def field_and_value(draw: st.DrawFn) -> tuple[str, str, str]:
    f = draw(st.sampled_from(FIELDS))
    return f.dotted, draw(set_value(f)), draw(CONTROLLERS)


@st.composite
def field_and_allowed_value(draw: st.DrawFn) -> tuple[str, str, str]:
    f = draw(st.sampled_from(FIELDS))
    return f.dotted, toml_value(draw(in_range(f))), draw(CONTROLLERS)


def test_every_config_field_is_fuzzed() -> None:
    """The walk finds every field (a new one needs no change here) with its bounds."""
    names = {f.dotted for f in FIELDS}
    assert {"robots.count", "physics.dt", "camera.principal_point", "layout.pucks",
            "controller.colour_back_up.tau_match", "experiment.seed"} <= names
    dt = next(f for f in FIELDS if f.dotted == "physics.dt")
    assert (dt.low, dt.low_open, dt.high, dt.high_open) == (0, True, 1.0, False)
    assert all(f.kind for f in FIELDS)  # every type has a strategy


@DEFAULT
@given(field_and_value())
@example(("controller.colour_back_up.bz_row_start", "0", "seeker"))  # floor 430 m off: 292 GiB
@example(("controller.colour_back_up.bz_row_start", "200", "seeker"))  # below the image
@example(("camera.principal_point", "[0.0, 0.0]", "wander"))  # inf * 0: a RuntimeWarning
def test_set_any_field_runs_clean_or_is_refused(case: tuple[str, str, str]) -> None:
    _run_set(*case)


@settings(DEFAULT, max_examples=25)
@given(field_and_allowed_value())
def test_allowed_values_run_clean_or_are_refused(case: tuple[str, str, str]) -> None:
    """Values within each field's own bounds: most run, the rest break a rule that joins
    fields (a stadium, a gripper that holds a puck, BZ on the floor)."""
    _run_set(*case)


@pytest.mark.slow
@SLOW
@given(field_and_value())
def test_set_any_field_runs_clean_or_is_refused_many(case: tuple[str, str, str]) -> None:
    _run_set(*case)


def _run_config(data: st.DataObject) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path, out = Path(tmp) / "c.toml", Path(tmp) / "out"
        path.write_bytes(toml_file(FIELDS, data))
        o = run_cli([*RUN, "--controller", data.draw(CONTROLLERS), "--config", str(path),
                     "--out", str(out)])
        check_clean_or_refused(o, out)


@settings(DEFAULT, max_examples=20)
@given(st.data())
def test_config_files_run_clean_or_are_refused(data: st.DataObject) -> None:
    _run_config(data)


@pytest.mark.slow
@SLOW
@given(st.data())
def test_config_files_run_clean_or_are_refused_many(data: st.DataObject) -> None:
    _run_config(data)


@st.composite
def grid_flags(draw: st.DrawFn) -> list[str]:
    """One or two ``--grid`` flags with their specs."""
    data = draw(st.data())
    # a label is public only on ``st.data()``'s draw, not on the composite's ``draw``
    return [g for _ in range(data.draw(st.integers(1, 2), label="axes"))
            for g in ("--grid", grid_spec(FIELDS, data))]


def _run_grid(grid: list[str]) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out"
        o = run_cli(["sweep", *grid, "--trials", "1", "--steps", "5", "--workers", "1",
                     "--quiet", "--out", str(out)], seconds=120)
        event(f"exit {o.status}")
        assert o.crash is None, explain(o)
        assert o.status in (0, 2), explain(o)
        if o.status == 2:
            assert o.stderr.count("\n") == 1 and o.stderr.startswith("error: "), explain(o)
            assert not out.exists(), explain(o)
        else:
            assert (out / "report.md").is_file() and (out / "trials.csv").is_file(), explain(o)


@settings(DEFAULT, max_examples=15)
@given(grid_flags())
@example(["--grid", "robots=1,2", "--grid", "controller.steer_away.forward=0.5"])
@example(["--grid", "controller.wander.turn_max_steps=1" + "0" * 60])  # file name too long
def test_grid_specs_run_clean_or_are_refused(grid: list[str]) -> None:
    _run_grid(grid)


@pytest.mark.slow
@settings(SLOW, max_examples=300)
@given(grid_flags())
def test_grid_specs_run_clean_or_are_refused_many(grid: list[str]) -> None:
    _run_grid(grid)


def test_a_config_file_that_is_not_text_is_one_line(tmp_path: Path) -> None:
    """Found by the fuzzer: bytes that are not UTF-8 raised UnicodeDecodeError."""
    path, out = tmp_path / "c.toml", tmp_path / "out"
    path.write_bytes(b"\xff\xfe[robots]\n")
    for argv in (["run", "--config", str(path), "--out", str(out)],
                 ["sweep", "--config", str(path), "--out", str(out)]):
        o = run_cli(argv)
        assert o.status == 2 and o.stderr.count("\n") == 1 and "--config" in o.stderr, \
            explain(o)
        assert not out.exists()


def test_a_run_that_fails_leaves_no_folder(tmp_path: Path,
                                           monkeypatch: pytest.MonkeyPatch) -> None:
    """Found by the fuzzer: a run that failed after starting left config.toml (and, failing
    at the end, all three files) in its folder."""

    def explode(self: Simulation, n: int = 1) -> None:
        raise FloatingPointError("the world blew up")

    monkeypatch.setattr(Simulation, "step", explode)
    out = tmp_path / "out"
    o = run_cli([*RUN, "--controller", "wander", "--out", str(out)])
    assert o.crash is not None and "blew up" in o.crash
    assert not out.exists()


#: configs the config validates today but cannot run (found by the fuzzer); the config.py
#: patch of issue 14 refuses them: non-finite numbers, numbers of no physical scale (huge or
#: denormal), and a
#: table with no room to place a robot (placement then never ends)
CANNOT_RUN = [("camera.k1", "nan"), ("camera.focal", "inf"), ("pucks.density", "inf"),
              ("table.length", "inf"), ("robots.max_speed", "1e300"),
              ("table.length", "1e300"), ("table.width", "5e-324"), ("robots.length", "125"),
              ("robots.density", "5e-324"), ("pucks.density", "5e-324")]


@pytest.mark.parametrize("dotted, text", CANNOT_RUN)
def test_the_config_refuses_what_cannot_run(dotted: str, text: str) -> None:
    with pytest.raises(ConfigError):
        Config.paper().with_overrides({dotted: parse_value(text)})
