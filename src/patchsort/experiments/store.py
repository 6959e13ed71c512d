"""A resumable folder of trial results.

Layout of a store folder::

    experiment.json     the manifest: base config, grid, trials, seeds, task keys
    trials/KEY.json     one file per finished trial, written atomically when it ends
    run.log             one line per run and per trial: times, hosts (never read back)
    .lock               held (flock) while a run writes into the folder

A folder whose manifest differs from the experiment being run is refused with a message
naming what differs, so one experiment's trials never mix with another's. Trial files hold
no times or hosts: the same seeds give byte-identical files however they were run.
"""

from __future__ import annotations

import fcntl
import json
import os
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from patchsort.experiments.grid import ExperimentSpec, Task
from patchsort.experiments.trial import TrialResult
from patchsort.outputs import OutputError, atomic_write, json_text

MANIFEST = "experiment.json"
TRIALS = "trials"
TRIAL_FORMAT = "patchsort-trial/1"


@dataclass(frozen=True)
class StoredTrial:
    """A trial read back from the store: its key, grid values and result."""

    key: str
    params: dict[str, Any]
    result: TrialResult


def trial_text(task: Task, result: TrialResult) -> str:
    """The trial file's content: deterministic JSON (floats as Python's shortest repr)."""
    data = {"format": TRIAL_FORMAT, "key": task.key, "params": dict(task.params),
            **result.to_dict()}
    return json.dumps(data, separators=(",", ":")) + "\n"


def check_out_dir(root: Path, flag: str = "--out") -> None:
    """Refuse, before anything is written, an ``--out`` that cannot hold an experiment."""
    if root.exists() and not root.is_dir():
        raise OutputError(f"{flag}: {root} exists and is not a folder")
    if root.is_dir() and not (root / MANIFEST).is_file():
        stray = [p.name for p in root.iterdir() if not p.name.startswith(".")]
        if stray:
            raise OutputError(f"{flag}: {root} is not empty and holds no {MANIFEST}; "
                              "choose a new or empty folder")


def _flatten(data: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(data, dict):
        out: dict[str, Any] = {}
        for k, v in data.items():
            out.update(_flatten(v, f"{prefix}{k}."))
        return out
    return {prefix.rstrip("."): data}


def manifest_difference(stored: dict[str, Any], new: dict[str, Any]) -> str | None:
    """The first thing that differs between two manifests, as words; None if they agree."""
    import tomllib

    for field in ("trials", "seed_base"):
        if stored.get(field) != new.get(field):
            return f"{field}: stored {stored.get(field)}, now {new.get(field)}"
    s_grid = {g["field"]: g["values"] for g in stored.get("grid", [])}
    n_grid = {g["field"]: g["values"] for g in new.get("grid", [])}
    if s_grid != n_grid:
        for field in sorted(set(s_grid) | set(n_grid)):
            if s_grid.get(field) != n_grid.get(field):
                return f"grid {field}: stored {s_grid.get(field)}, now {n_grid.get(field)}"
        return "grid order differs"
    if stored.get("base_config") != new.get("base_config"):
        a = _flatten(tomllib.loads(stored.get("base_config", "")))
        b = _flatten(tomllib.loads(new.get("base_config", "")))
        for field in sorted(set(a) | set(b)):
            if a.get(field) != b.get(field):
                return f"{field}: stored {a.get(field)}, now {b.get(field)}"
    if stored != new:
        return "the manifest format differs"
    return None


class Store:
    """One experiment's folder. Use ``open(spec)`` around a run (lock, manifest, resume)."""

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)
        self.trials_dir = self.root / TRIALS

    # ---- a run ---------------------------------------------------------------
    @contextmanager
    def open(self, spec: ExperimentSpec, flag: str = "--out") -> Iterator[Store]:
        """Lock the folder, check or write the manifest, and clear stale temporary files.

        Raises:
            OutputError: the folder is a file, holds other files, is in use, or holds a
                different experiment.
        """
        check_out_dir(self.root, flag)
        new = spec.manifest()
        if (self.root / MANIFEST).is_file():
            self._check_manifest(new, flag)
        self.root.mkdir(parents=True, exist_ok=True)
        with self._lock(flag):
            if not (self.root / MANIFEST).is_file():
                atomic_write(self.root / MANIFEST, json_text(new))
            else:
                self._check_manifest(new, flag)
            self.trials_dir.mkdir(exist_ok=True)
            for stale in self.trials_dir.glob(".*.tmp"):  # left by a killed run
                stale.unlink(missing_ok=True)
            yield self

    def _check_manifest(self, new: dict[str, Any], flag: str) -> None:
        diff = manifest_difference(self.manifest(), new)
        if diff is not None:
            raise OutputError(f"{flag}: {self.root} holds a different experiment ({diff}); "
                              "use another folder")

    @contextmanager
    def _lock(self, flag: str) -> Iterator[IO[str]]:
        fh = open(self.root / ".lock", "a")  # noqa: SIM115 - held for the whole run
        try:
            try:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise OutputError(f"{flag}: {self.root} is in use by another patchsort "
                                  "run") from None
            yield fh
        finally:
            fh.close()

    def path(self, key: str) -> Path:
        return self.trials_dir / f"{key}.json"

    def finished(self, tasks: list[Task]) -> set[str]:
        """Keys of the tasks whose trial file exists; a file that belongs to another trial
        is an error (it is never overwritten)."""
        done = set()
        for task in tasks:
            p = self.path(task.key)
            if not p.is_file():
                continue
            stored = self.read(p)
            if stored.result.config_toml != task.config_toml or stored.result.seed != task.seed:
                raise OutputError(f"{p}: holds a trial that does not match this experiment; "
                                  "move it away to rerun it")
            done.add(task.key)
        return done

    def save(self, task: Task, result: TrialResult) -> None:
        """Write one finished trial (atomically: a half-written file never exists)."""
        atomic_write(self.path(task.key), trial_text(task, result))

    def log(self, line: str) -> None:
        """Append a line to ``run.log`` (times and hosts live here, not in trial files)."""
        with open(self.root / "run.log", "a") as fh:
            fh.write(line.rstrip("\n") + "\n")
            fh.flush()
            os.fsync(fh.fileno())

    # ---- reading -------------------------------------------------------------
    def manifest(self) -> dict[str, Any]:
        p = self.root / MANIFEST
        try:
            data: dict[str, Any] = json.loads(p.read_text())
        except FileNotFoundError:
            raise OutputError(f"{self.root}: no {MANIFEST}; not a patchsort results "
                              "folder") from None
        except (json.JSONDecodeError, UnicodeDecodeError) as err:
            raise OutputError(f"{p}: not a valid manifest ({err})") from None
        return data

    def spec(self) -> ExperimentSpec:
        try:
            return ExperimentSpec.from_manifest(self.manifest())
        except (KeyError, TypeError) as err:
            raise OutputError(f"{self.root / MANIFEST}: missing field {err}") from None

    @staticmethod
    def read(path: Path) -> StoredTrial:
        try:
            data = json.loads(path.read_text())
            return StoredTrial(key=data["key"], params=dict(data["params"]),
                               result=TrialResult.from_dict(data))
        except (json.JSONDecodeError, KeyError, TypeError, ValueError) as err:
            raise OutputError(f"{path}: not a valid trial file ({err})") from None

    def load(self) -> list[StoredTrial]:
        """The stored trials of this experiment, in task order (missing ones left out)."""
        keys = self.manifest().get("tasks", [])
        return [self.read(self.path(k)) for k in keys if self.path(k).is_file()]
