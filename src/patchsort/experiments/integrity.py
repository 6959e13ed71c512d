"""Checking a whole store folder: what ``patchsort verify`` reports, one line per problem.

Each trial file is checked for its format and checksum, for its key, grid values and seed
against the experiment's task of that name (task keys come from the manifest), for its
config against the manifest's base config with the task's grid values and seed, for rows
and layouts complete to the last step, for a damage tally exactly when the experiment
records one, and (new format) for its provenance block. Nothing
is changed: a resumed run or ``patchsort report`` quarantines bad files, ``verify`` only
reads.

Problems make the store untrustworthy (exit status 1). Notes do not: legacy files
(``patchsort-trial/1``) have no checksum to check, so they are counted in one note line
rather than reported one by one as problems (every other check still runs on them);
quarantined files, leftover temporary files and trials not yet run are notes too: a
partly run store is a valid store.
"""

from __future__ import annotations

import tomllib
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from patchsort.experiments.grid import ExperimentSpec, Task
from patchsort.experiments.provenance import version_of
from patchsort.experiments.store import (
    LEGACY_FORMAT,
    MANIFEST,
    QUARANTINE,
    TRIALS,
    Store,
    StoredTrial,
    TrialFileError,
    completeness_problem,
    decode_trial,
    flatten,
)
from patchsort.outputs import OutputError


@dataclass
class Findings:
    """What ``verify_store`` found: problem lines, note lines and counts."""

    problems: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    checked: int = 0
    tasks: int = 0

    @property
    def clean(self) -> bool:
        return not self.problems


def config_problem(stored_toml: str, task: Task, spec: ExperimentSpec,
                   base: dict[str, Any]) -> str | None:
    """How a trial's config differs from its experiment's: the manifest's base config with
    the task's grid values, seed and (clear placement) robot poses, compared field by field,
    so that a config written by another version of the config schema is judged by its
    values; None when it agrees."""
    if stored_toml == task.config_toml:
        return None
    try:
        have = flatten(tomllib.loads(stored_toml))
    except tomllib.TOMLDecodeError as err:
        return f"config_toml is not TOML ({err})"
    want = dict(base)
    combo = dict(task.params)
    for axis in spec.axes:
        want[axis.field] = combo.get(axis.name, combo.get(axis.field))
    want["experiment.seed"] = task.seed
    if spec.placement != "random":  # the poses are the seed's, in the task's config
        want["layout.robots"] = flatten(tomllib.loads(task.config_toml)).get("layout.robots")
    want.update(_selected_plugin_section(task, want))
    for name in sorted(set(have) | set(want)):
        if have.get(name) != want.get(name):
            return (f"config differs from the experiment's ({name}: stored "
                    f"{have.get(name)!r}, expected {want.get(name)!r})")
    return None


def _selected_plugin_section(task: Task, want: dict[str, Any]) -> dict[str, Any]:
    """The fields of the selected plugin controller's section ``controller.<name>`` as the
    task's config holds them, when the experiment's base config holds none: validating a
    config that selects a plugin with parameters adds the section with its defaults
    (``config.ControllerConfig``), which a base config of another controller lacks."""
    name = want.get("controller.name")
    prefix = f"controller.{name}."
    if not isinstance(name, str) or any(k.startswith(prefix) for k in want):
        return {}
    return {k: v for k, v in flatten(tomllib.loads(task.config_toml)).items()
            if k.startswith(prefix)}


def trial_problems(stored: StoredTrial, name: str, task: Task, spec: ExperimentSpec,
                   base: dict[str, Any]) -> list[str]:
    """Every problem of one decoded trial file named ``name`` (without ``.json``)."""
    out = []
    if stored.key != name:
        out.append(f"holds key {stored.key!r}, not its name's {name!r}")
    want_params = dict(task.params)
    if stored.params != want_params:
        out.append(f"params {stored.params}, expected {want_params}")
    if stored.result.seed != task.seed:
        out.append(f"seed {stored.result.seed}, expected {task.seed}")
    problem = config_problem(stored.result.config_toml, task, spec, base)
    if problem:
        out.append(problem)
    problem = completeness_problem(stored.result)
    if problem:
        out.append(problem)
    if task.damage and stored.result.damage is None:
        out.append("no damage tally, though the experiment records one")
    elif not task.damage and stored.result.damage is not None:
        out.append("a damage tally the experiment does not record")
    if stored.format != LEGACY_FORMAT and stored.provenance is None:
        out.append("no provenance block")
    return out


def verify_store(root: Path) -> Findings:
    """Check every file of the store at ``root`` (read-only).

    Raises:
        OutputError: ``root`` is not a folder, or holds no readable manifest.
    """
    if not root.is_dir():
        raise OutputError(f"{root}: not a folder")
    store = Store(root)
    manifest = store.manifest()
    spec = store.spec()
    tasks = {t.key: t for t in spec.tasks()}
    listed = manifest.get("tasks", [])
    found = Findings(tasks=len(tasks))
    if list(listed) != list(tasks):
        found.problems.append(f"{root / MANIFEST}: its task list does not match its grid, "
                              "trials and seeds")
    base = flatten(tomllib.loads(spec.base_toml))
    legacy = 0
    versions: Counter[str] = Counter()
    names = sorted(store.trials_dir.glob("*.json")) if store.trials_dir.is_dir() else []
    for path in names:
        task = tasks.get(path.stem)
        if task is None or path.stem not in listed:
            found.problems.append(f"{path}: not a trial of this experiment (no task "
                                  f"{path.stem!r} in {MANIFEST})")
            continue
        found.checked += 1
        try:
            stored = decode_trial(path.read_bytes().decode(), path)
        except UnicodeDecodeError as err:
            found.problems.append(f"{path}: not text ({err.reason})")
            continue
        except TrialFileError as err:
            found.problems.append(f"{path}: {err.reason}")
            continue
        legacy += stored.format == LEGACY_FORMAT
        versions[version_of(stored.provenance)] += 1
        found.problems += [f"{path}: {p}" for p in trial_problems(stored, path.stem, task,
                                                                  spec, base)]
    if len(versions) > 1:
        listed = ", ".join(f"{v}: {n}" for v, n in sorted(versions.items()))
        found.notes.append(f"the trials come from {len(versions)} patchsort versions "
                           f"({listed}); report.md says the store is mixed")
    if legacy:
        found.notes.append(f"{legacy} trial file{'s' if legacy != 1 else ''} in the legacy "
                           f"format {LEGACY_FORMAT}: no checksum and no provenance to check")
    quarantined = list((root / TRIALS / QUARANTINE).glob("*")) if store.trials_dir.is_dir() \
        else []
    if quarantined:
        found.notes.append(f"{len(quarantined)} file(s) in {root / TRIALS / QUARANTINE} "
                           "(moved aside as invalid; their trials were rerun or are missing)")
    stale = list(store.trials_dir.glob(".*.tmp")) if store.trials_dir.is_dir() else []
    if stale:
        found.notes.append(f"{len(stale)} temporary file(s) left by a killed run "
                           f"(removed by the next run)")
    missing = len(tasks) - found.checked
    if missing > 0:
        found.notes.append(f"{missing} of {len(tasks)} trials not stored yet")
    return found
