"""Helpers of the fuzz tests: the config's fields from its pydantic models, and the command
line run in this process with its outcome judged.

``config_fields`` walks ``patchsort.config.Config`` so that a field added to the config is
fuzzed without touching the tests. ``run_cli`` runs ``patchsort.cli.main`` in this process
(a subprocess per example would cost a second of start-up each), with a wall-clock alarm so
that a hang fails the example instead of the suite.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import signal
import time
import traceback
import types
import typing
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import annotated_types as at
from hypothesis import event
from pydantic import BaseModel

from patchsort.cli import main
from patchsort.config import Config

#: files a clean ``patchsort run`` leaves in its folder
RUN_FILES = {"config.toml", "metrics.csv", "final_state.json"}


@dataclass(frozen=True)
class Field:
    """One leaf of the config: its dotted name, type and bounds (None: unbounded)."""

    dotted: str
    annotation: Any
    default: Any
    low: float | None = None
    low_open: bool = False
    high: float | None = None
    high_open: bool = False
    min_length: int | None = None
    max_length: int | None = None

    @property
    def kind(self) -> str:
        """``bool``, ``int``, ``float``, ``str``, ``literal``, ``str_list``, ``float_list``,
        ``pair``, ``pucks``, ``poses``, ``lab_map`` (class name -> Lab triple): what a
        right-typed value looks like."""
        ann = _strip_none(self.annotation)
        if typing.get_origin(ann) is typing.Literal:
            return "literal"
        if ann is bool:
            return "bool"
        if ann in (int, float, str):
            return ann.__name__
        if typing.get_origin(ann) is tuple:
            return "pair"
        if typing.get_origin(ann) is dict:
            return "lab_map"
        if typing.get_origin(ann) is list:
            (item,) = typing.get_args(ann)
            if item is str:
                return "str_list"
            if item is float:
                return "float_list"
            return "pucks" if str in typing.get_args(item) else "poses"
        raise TypeError(f"{self.dotted}: no strategy for {ann!r}; add one to the fuzz tests")

    @property
    def options(self) -> tuple[Any, ...]:
        """The allowed values of a ``literal`` field."""
        return typing.get_args(_strip_none(self.annotation))


def _strip_none(ann: Any) -> Any:
    if typing.get_origin(ann) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(ann) if a is not type(None)]
        if len(args) == 1:
            return args[0]
    return ann


def config_fields(model: type[BaseModel] = Config, prefix: str = "") -> list[Field]:
    """Every leaf field of the config models, with the bounds pydantic checks."""
    out: list[Field] = []
    for name, info in model.model_fields.items():
        ann = info.annotation
        section = _strip_none(ann)  # an optional section too (camera.colour_model)
        if isinstance(section, type) and issubclass(section, BaseModel):
            out += config_fields(section, f"{prefix}{name}.")
            continue
        bounds: dict[str, Any] = {}
        for m in info.metadata:
            if isinstance(m, at.Gt):
                bounds.update(low=m.gt, low_open=True)
            elif isinstance(m, at.Ge):
                bounds.update(low=m.ge)
            elif isinstance(m, at.Lt):
                bounds.update(high=m.lt, high_open=True)
            elif isinstance(m, at.Le):
                bounds.update(high=m.le)
            elif isinstance(m, at.MinLen):
                bounds.update(min_length=m.min_length)
            elif isinstance(m, at.MaxLen):
                bounds.update(max_length=m.max_length)
        default = info.get_default(call_default_factory=True)
        out.append(Field(f"{prefix}{name}", ann, default, **bounds))
    return out


def toml_value(value: Any) -> str:
    """``value`` as a TOML literal (what ``--set FIELD=VALUE`` parses back to it)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return json.dumps(value)  # a JSON string is a TOML basic string for these
    if isinstance(value, list | tuple):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {toml_value(v)}"
                               for k, v in value.items()) + "}"
    raise TypeError(f"no TOML literal for {value!r}")


class Hang(Exception):
    """The command ran past its time limit."""


@contextlib.contextmanager
def time_limit(seconds: float) -> Iterator[None]:
    """Raise ``Hang`` in this (the main) thread after ``seconds`` of wall time. An outer
    alarm (pytest-timeout's) is put back afterwards with the time it had left."""

    def alarm(signum: int, frame: Any) -> None:
        raise Hang(f"still running after {seconds:g} s")

    old = signal.signal(signal.SIGALRM, alarm)
    start = time.monotonic()
    outer, interval = signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
        if outer:
            left = max(outer - (time.monotonic() - start), 1e-3)
            signal.setitimer(signal.ITIMER_REAL, left, interval)


@dataclass(frozen=True)
class Outcome:
    """What one command did: exit status, its streams, and the traceback if it raised."""

    argv: tuple[str, ...]
    status: int | None
    stdout: str
    stderr: str
    crash: str | None
    warned: tuple[str, ...] = ()


def run_cli(argv: Sequence[str], seconds: float = 60.0) -> Outcome:
    """``patchsort.cli.main(argv)`` in this process, its streams captured; an exception
    (``SystemExit`` included) or a hang is kept as ``crash`` instead of raised."""
    out, err = io.StringIO(), io.StringIO()
    status: int | None = None
    crash = None
    with (contextlib.redirect_stdout(out), contextlib.redirect_stderr(err),
          warnings.catch_warnings(record=True) as caught):
        warnings.simplefilter("always")
        try:
            with time_limit(seconds):
                status = main(list(argv))
        except BaseException:  # every escape is the finding
            crash = traceback.format_exc()
    warned = tuple(f"{w.category.__name__}: {w.message}" for w in caught)
    return Outcome(tuple(argv), status, out.getvalue(), err.getvalue(), crash, warned)


def explain(o: Outcome) -> str:
    """The outcome for an assertion message: the command, status, stderr and traceback."""
    return (f"patchsort {' '.join(o.argv)}\nexit {o.status}\nstderr: {o.stderr!r}\n"
            f"warnings: {list(o.warned)}\n{o.crash or ''}")


def check_clean_or_refused(o: Outcome, out: Path, steps: int = 5) -> None:
    """The fuzz property of ``patchsort run``: either a clean run of ``steps`` steps
    (exit 0, the three files, finite numbers, nothing on stderr) or one line on stderr
    with exit 2 and no output folder at all."""
    event(f"exit {o.status}")  # the share of clean runs, in --hypothesis-show-statistics
    assert o.crash is None, explain(o)
    assert o.status in (0, 2), explain(o)
    if o.status == 2:
        assert o.stderr.count("\n") == 1 and o.stderr.startswith("error: "), explain(o)
        assert not out.exists(), f"partial output folder {sorted(out.iterdir())}\n{explain(o)}"
        return
    assert o.stderr == "" and not o.warned, explain(o)
    assert {p.name for p in out.iterdir()} == RUN_FILES, explain(o)
    state = json.loads((out / "final_state.json").read_text(),
                       parse_constant=lambda c: pytest_fail(f"{c} in final_state.json", o))
    assert state["step"] == steps, explain(o)
    numbers = [v for body in state["pucks"] + state["robots"] for v in body.values()
               if isinstance(v, float)]
    assert all(math.isfinite(v) for v in numbers), explain(o)
    Config.load(out / "config.toml")  # the stored config loads again


def pytest_fail(message: str, o: Outcome) -> Any:
    raise AssertionError(f"{message}\n{explain(o)}")
