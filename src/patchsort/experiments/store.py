"""A resumable folder of trial results.

Layout of a store folder::

    experiment.json     the manifest: base config, grid, trials, seeds, task keys
    trials/KEY.json     one file per finished trial, written atomically when it ends
    trials/quarantine/  trial files that failed to parse or to check, moved aside (never
                        deleted, never overwritten); their trials are run again
    run.log             one line per run and per trial: times, hosts (never read back)
    .lock               held (flock) while a run writes into the folder

A folder whose manifest differs from the experiment being run is refused with a message
naming what differs, so one experiment's trials never mix with another's.

A trial file (format ``patchsort-trial/2``) is one JSON object in two parts:

* the *content*: ``format``, ``key``, ``params`` and the ``TrialResult`` (seed, config,
  colours, columns, rows, layouts, and ``damage`` in a stability trial), then ``sha256``,
  the SHA-256 of the content written as compact JSON (``content_text``). The content is
  deterministic: the same seeds give the same content, byte for byte, however the trial
  was run (serially, on a pool, on Dask).
* ``provenance``, last: the patchsort version, git commit, Python and library versions, the
  platform and the wall time (``patchsort.experiments.provenance``).

The two promises pull apart: provenance must say when and where, identical results must not
depend on it. So the provenance block is excluded from the checksum and from the
byte-identity promise; ``deterministic_text`` gives a file without it, which is what two
runs of the same seeds agree on byte for byte.

Files of the first format, ``patchsort-trial/1`` (the content alone: no checksum, no
provenance), are read as *legacy* files: they count as finished trials, and their structure
(key, config, rows to the last step) is checked as for new files; ``patchsort verify`` notes
that they cannot be checked against a checksum (a note, not a problem: they were valid when
written and the repository's stored results are of this format). Their version is
``unknown``.

A file that does not parse or check is quarantined (one warning line on stderr) and its
trial counts as missing. A file that parses and checks but holds *another* trial (another
config or seed) is refused instead: that is a mix-up of folders, not damage, and rerunning
would hide it.
"""

from __future__ import annotations

import dataclasses
import fcntl
import hashlib
import json
import os
import sys
import tomllib
from collections import Counter
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from patchsort.config import Config, ConfigError
from patchsort.experiments.grid import ExperimentSpec, Task
from patchsort.experiments.provenance import trial_provenance, version_of
from patchsort.experiments.trial import TrialResult
from patchsort.outputs import OutputError, atomic_write, json_text

MANIFEST = "experiment.json"
TRIALS = "trials"
QUARANTINE = "quarantine"
TRIAL_FORMAT = "patchsort-trial/2"
LEGACY_FORMAT = "patchsort-trial/1"
#: the members of a trial file that are not part of its checksummed content
NOT_CONTENT = ("sha256", "provenance")


class TrialFileError(OutputError):
    """A trial file that does not parse or check; ``reason`` says why, in a few words."""

    def __init__(self, path: Path, reason: str) -> None:
        super().__init__(f"{path}: not a valid trial file ({reason})")
        self.path = path
        self.reason = reason


@dataclass(frozen=True)
class StoredTrial:
    """A trial read back from the store: its key, grid values and result, the file's format
    and its provenance (None in legacy files)."""

    key: str
    params: dict[str, Any]
    result: TrialResult
    format: str = TRIAL_FORMAT
    provenance: dict[str, Any] | None = dataclasses.field(default=None, compare=False)


def content_text(content: Mapping[str, Any]) -> str:
    """The checksummed text of a trial's content: compact JSON, floats as Python's shortest
    repr (which reads back to the same float, so the text of a parsed file is the text
    that was written)."""
    return json.dumps(dict(content), separators=(",", ":"))


def checksum(content: Mapping[str, Any]) -> str:
    """SHA-256 (hex) of ``content_text(content)``."""
    return hashlib.sha256(content_text(content).encode()).hexdigest()


def trial_content(task: Task, result: TrialResult) -> dict[str, Any]:
    """A trial's deterministic content: format, key, grid values and the result."""
    return {"format": TRIAL_FORMAT, "key": task.key, "params": dict(task.params),
            **result.to_dict()}


def trial_text(task: Task, result: TrialResult,
               provenance: Mapping[str, Any] | None = None) -> str:
    """The trial file's text: the content, its ``sha256``, then the ``provenance`` block
    (left out when None). Without provenance the text is deterministic."""
    content = trial_content(task, result)
    data: dict[str, Any] = {**content, "sha256": checksum(content)}
    if provenance is not None:
        data["provenance"] = dict(provenance)
    return json.dumps(data, separators=(",", ":")) + "\n"


def deterministic_text(text: str) -> str:
    """A trial file's text without its provenance block: the part that the same seeds give
    byte for byte however they were run (what the byte-identity tests compare)."""
    data = json.loads(text)
    data.pop("provenance", None)
    return json.dumps(data, separators=(",", ":")) + "\n"


def completeness_problem(result: TrialResult) -> str | None:
    """What is missing from a trial's rows and layouts, given its own config's
    ``experiment.steps`` and ``metrics.log_every``; None when complete."""
    try:
        cfg = tomllib.loads(result.config_toml)
        steps = int(cfg["experiment"]["steps"])
        every = int(cfg["metrics"]["log_every"])
    except (tomllib.TOMLDecodeError, KeyError, TypeError, ValueError) as err:
        return f"config_toml without experiment.steps or metrics.log_every ({err})"
    if every < 1:
        return f"metrics.log_every is {every}"
    want = [float(s) for s in range(0, steps + 1, every)]
    have = [r[0] if r else None for r in result.rows]
    if have != want:
        last = have[-1] if have else None
        return (f"rows incomplete: {len(have)} rows ending at step {last}, expected "
                f"{len(want)} rows from 0 to step {int(want[-1])} every {every}")
    width = len(result.columns)
    bad = next((i for i, r in enumerate(result.rows) if len(r) != width), None)
    if bad is not None:
        return f"row {bad} has {len(result.rows[bad])} values, expected {width}"
    lay_steps = [lay.step for lay in result.layouts]
    if lay_steps != [0, steps // 2, steps]:
        return f"layouts at steps {lay_steps}, expected [0, {steps // 2}, {steps}]"
    if any(len(lay.metrics) != width - 1 or len(lay.puck_xy) != len(lay.puck_colour)
           for lay in result.layouts):
        return "a layout's metrics or pucks do not match its columns"
    return None


def checksum_problem(data: Mapping[str, Any]) -> str | None:
    """What is wrong with a parsed trial file's format and checksum; None when it checks
    (a legacy file has no checksum to check)."""
    fmt = data.get("format")
    if fmt == LEGACY_FORMAT:
        return None
    if fmt != TRIAL_FORMAT:
        return f"unknown format {fmt!r} (expected {TRIAL_FORMAT} or {LEGACY_FORMAT})"
    if "sha256" not in data:
        return "no sha256"
    if data["sha256"] != checksum({k: v for k, v in data.items() if k not in NOT_CONTENT}):
        return "checksum mismatch: its content changed after it was written"
    return None


def decode_trial(text: str, path: Path) -> StoredTrial:
    """A trial file's text as a ``StoredTrial``: JSON, format, checksum (not in legacy
    files) and fields checked; rows not checked (``parse_trial`` does that too).

    Raises:
        TrialFileError: naming the first thing wrong.
    """
    try:
        data = json.loads(text)
    except json.JSONDecodeError as err:
        raise TrialFileError(path, f"not JSON: {err}") from None
    if not isinstance(data, dict):
        raise TrialFileError(path, "not a JSON object")
    problem = checksum_problem(data)
    if problem is not None:
        raise TrialFileError(path, problem)
    try:
        key, params = data["key"], data["params"]
        if not isinstance(key, str) or not isinstance(params, dict):
            raise TypeError("key must be text and params an object")
        result = TrialResult.from_dict(data)
    except (KeyError, TypeError, ValueError, IndexError) as err:
        raise TrialFileError(path, f"{type(err).__name__}: {err}") from None
    prov = data.get("provenance")
    return StoredTrial(key=key, params=dict(params), result=result, format=str(data["format"]),
                       provenance=prov if isinstance(prov, dict) else None)


def parse_trial(text: str, path: Path) -> StoredTrial:
    """``decode_trial``, then rows and layouts checked complete to the last step: what a
    resumed run or a report accepts as a finished trial.

    Raises:
        TrialFileError: naming the first thing wrong.
    """
    stored = decode_trial(text, path)
    problem = completeness_problem(stored.result)
    if problem is not None:
        raise TrialFileError(path, problem)
    return stored


@dataclass(frozen=True)
class Scan:
    """What a store holds for a task list: finished keys, and their patchsort versions."""

    done: frozenset[str]
    versions: Counter[str]


def check_out_dir(root: Path, flag: str = "--out") -> None:
    """Refuse, before anything is written, an ``--out`` that cannot hold an experiment."""
    if root.exists() and not root.is_dir():
        raise OutputError(f"{flag}: {root} exists and is not a folder")
    if root.is_dir() and not (root / MANIFEST).is_file():
        stray = [p.name for p in root.iterdir() if not p.name.startswith(".")]
        if stray:
            raise OutputError(f"{flag}: {root} is not empty and holds no {MANIFEST}; "
                              "choose a new or empty folder")


def flatten(data: Any, prefix: str = "") -> dict[str, Any]:
    """A nested mapping (a parsed TOML config) as one level of dotted field names."""
    if isinstance(data, dict):
        out: dict[str, Any] = {}
        for k, v in data.items():
            out.update(flatten(v, f"{prefix}{k}."))
        return out
    return {prefix.rstrip("."): data}


def manifest_difference(stored: dict[str, Any], new: dict[str, Any]) -> str | None:
    """The first thing that differs between two manifests, as words; None if they agree."""
    for field in ("trials", "seed_base"):
        if stored.get(field) != new.get(field):
            return f"{field}: stored {stored.get(field)}, now {new.get(field)}"
    if stored.get("report", "paper") != new.get("report", "paper"):
        return (f"report: stored {stored.get('report', 'paper')}, now "
                f"{new.get('report', 'paper')} (a comparison and a sweep never share a folder)")
    for field, default in (("placement", "random"), ("damage", False)):
        if stored.get(field, default) != new.get(field, default):
            return f"{field}: stored {stored.get(field, default)}, now {new.get(field, default)}"
    s_grid = {g["field"]: g["values"] for g in stored.get("grid", [])}
    n_grid = {g["field"]: g["values"] for g in new.get("grid", [])}
    if s_grid != n_grid:
        for field in sorted(set(s_grid) | set(n_grid)):
            if s_grid.get(field) != n_grid.get(field):
                return f"grid {field}: stored {s_grid.get(field)}, now {n_grid.get(field)}"
        return "grid order differs"
    if stored.get("base_config") != new.get("base_config"):
        a = flatten(tomllib.loads(_filled(stored.get("base_config", ""))))
        b = flatten(tomllib.loads(_filled(new.get("base_config", ""))))
        for field in sorted(set(a) | set(b)):
            if a.get(field) != b.get(field):
                return f"{field}: stored {a.get(field)}, now {b.get(field)}"
    rest = {k: v for k, v in stored.items() if k != "base_config"}
    if rest != {k: v for k, v in new.items() if k != "base_config"}:
        return "the manifest format differs"
    return None


def _filled(text: str) -> str:
    """A stored config with today's defaults filled in for fields added since it was
    written (a new field's default keeps the old behaviour, so such a store resumes); the
    text as it is if it no longer validates (the field-by-field difference then names it)."""
    try:
        return Config.from_toml(text, source="manifest").to_toml()
    except (ConfigError, ValueError):
        return text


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

    def scan(self, tasks: list[Task]) -> Scan:
        """The tasks whose trial file exists and checks, with the versions that made them.

        A file that does not parse or check is quarantined (one warning line) and its task
        counts as missing, so it runs again.

        Raises:
            OutputError: a valid file holds another trial (it is never overwritten).
        """
        done: set[str] = set()
        versions: Counter[str] = Counter()
        for task in tasks:
            p = self.path(task.key)
            if not p.is_file():
                continue
            try:
                stored = self.read(p)
            except TrialFileError as err:
                self.quarantine(p, err.reason, "its trial runs again")
                continue
            if (stored.key != task.key or stored.result.config_toml != task.config_toml
                    or stored.result.seed != task.seed
                    or (stored.result.damage is not None) != task.damage):
                raise OutputError(f"{p}: holds a trial that does not match this experiment; "
                                  "move it away to rerun it")
            done.add(task.key)
            versions[version_of(stored.provenance)] += 1
        return Scan(frozenset(done), versions)

    def finished(self, tasks: list[Task]) -> set[str]:
        """Keys of the tasks whose trial file exists and checks (see ``scan``)."""
        return set(self.scan(tasks).done)

    def quarantine(self, path: Path, reason: str, then: str) -> Path | None:
        """Move a bad trial file to ``trials/quarantine/`` under a name not yet taken there,
        and say so in one line on stderr (and in ``run.log``); the moved path, or None if it
        could not be moved (it is then left where it is, and left out)."""
        folder = self.trials_dir / QUARANTINE
        try:
            folder.mkdir(parents=True, exist_ok=True)
            dest = _move_unique(path, folder)
        except OSError as err:
            print(f"warning: {path}: not a valid trial file ({reason}); cannot move it to "
                  f"{folder} ({err.strerror or err}), so it is left out", file=sys.stderr)
            return None
        if dest is None:  # gone meanwhile (another reader moved it)
            return None
        print(f"warning: {path}: not a valid trial file ({reason}); moved to {dest}, "
              f"{then}", file=sys.stderr)
        try:
            self.log(f"quarantined {path.name} -> {dest.relative_to(self.root)}: {reason}")
        except OSError:
            pass
        return dest

    def save(self, task: Task, result: TrialResult,
             provenance: Mapping[str, Any] | None = None) -> None:
        """Write one finished trial (atomically: a half-written file never exists), with
        ``provenance`` (default: this process's environment, wall time not measured)."""
        prov = trial_provenance(None) if provenance is None else provenance
        atomic_write(self.path(task.key), trial_text(task, result, prov))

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
            manifest = self.manifest()
            if "evolve" in manifest:  # a generation of ``patchsort evolve``
                from patchsort.experiments.generation import GenerationSpec

                return GenerationSpec.from_manifest(manifest)
            return ExperimentSpec.from_manifest(manifest)
        except (KeyError, TypeError) as err:
            raise OutputError(f"{self.root / MANIFEST}: missing field {err}") from None
        except ValueError as err:
            raise OutputError(f"{self.root / MANIFEST}: {err}") from None

    @staticmethod
    def read(path: Path) -> StoredTrial:
        """One trial file, parsed and checked (``parse_trial``).

        Raises:
            TrialFileError: it cannot be read, does not parse or does not check.
        """
        try:
            text = path.read_text()
        except UnicodeDecodeError as err:
            raise TrialFileError(path, f"not text: {err.reason}") from None
        return parse_trial(text, path)

    def load(self) -> list[StoredTrial]:
        """The stored trials of this experiment, in task order (missing ones left out; a file
        that does not parse or check is quarantined and left out)."""
        keys = self.manifest().get("tasks", [])
        out = []
        for k in keys:
            p = self.path(k)
            if not p.is_file():
                continue
            try:
                out.append(self.read(p))
            except TrialFileError as err:
                self.quarantine(p, err.reason, "rerun the experiment to compute it again")
        return out


def _move_unique(path: Path, folder: Path) -> Path | None:
    """Move ``path`` into ``folder`` as ``NAME``, ``NAME.1``, ... (stem.N.suffix), never
    replacing a file there: a hard link fails when the name is taken, then the original
    goes. None if ``path`` no longer exists."""
    for n in range(10_000):
        name = path.name if n == 0 else f"{path.stem}.{n}{path.suffix}"
        dest = folder / name
        try:
            os.link(path, dest)
        except FileExistsError:
            continue
        except FileNotFoundError:
            return None
        except OSError:  # no hard links on this file system: check, then rename
            if dest.exists():
                continue
            os.rename(path, dest)
            return dest
        path.unlink(missing_ok=True)
        return dest
    raise OSError(f"no free name for {path.name} in {folder}")
