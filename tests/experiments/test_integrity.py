"""Stores that check themselves: checksummed trial files, quarantine of bad files on
resume and report, ``patchsort verify``, provenance, legacy files, and the refusal to mix
patchsort versions in one store."""

from __future__ import annotations

import hashlib
import json
import platform
import shutil
import subprocess
import sys
import tomllib
from collections.abc import Callable
from importlib import metadata
from pathlib import Path
from typing import Any

import pytest
from exp_helpers import tiny_spec, trial_bytes

import patchsort
from patchsort.cli import build_parser, main
from patchsort.experiments import sweep
from patchsort.experiments.provenance import _read_git_head, git_commit, version_lines
from patchsort.experiments.runner import run_experiment
from patchsort.experiments.store import (
    LEGACY_FORMAT,
    TRIAL_FORMAT,
    Store,
    TrialFileError,
    checksum,
    deterministic_text,
    trial_text,
)
from patchsort.experiments.trial import run_trial
from patchsort.outputs import OutputError
from patchsort.reports.build import build_report

ROOT = Path(__file__).resolve().parents[2]
#: three trials of 300 steps, 2 robots; the CLI form of it
SPEC = tiny_spec(steps=300, trials=3, robots=(2,))
ARGS = ["reproduce", "--controllers", "wander", "--robots", "2", "--trials", "3",
        "--steps", "300", "--quiet", "--workers", "1"]
KEYS = [t.key for t in SPEC.tasks()]


@pytest.fixture(scope="module")
def pristine(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("pristine") / "store"
    run_experiment(SPEC, out, workers=1, progress=False)
    return out


@pytest.fixture
def store(pristine: Path, tmp_path: Path) -> Path:
    """A fresh copy of the finished three-trial store."""
    return Path(shutil.copytree(pristine, tmp_path / "store"))


def trial(folder: Path, i: int) -> Path:
    return folder / "trials" / f"{KEYS[i]}.json"


def rewrite(path: Path, change: Callable[[dict[str, Any]], None], rehash: bool = True) -> None:
    """Change a trial file's data; with ``rehash`` its checksum is made to fit again (a
    well-formed file with wrong content, as a bug or a hand edit would leave)."""
    data = json.loads(path.read_text())
    change(data)
    if rehash and "sha256" in data:
        data["sha256"] = checksum({k: v for k, v in data.items()
                                   if k not in ("sha256", "provenance")})
    path.write_text(json.dumps(data, separators=(",", ":")) + "\n")


def verify(folder: Path, capsys: pytest.CaptureFixture[str]) -> tuple[int, list[str], str]:
    capsys.readouterr()
    code = main(["verify", str(folder)])
    cap = capsys.readouterr()
    return code, cap.out.splitlines(), cap.err


# ---- checksums and provenance ------------------------------------------------------------
def test_trial_file_has_a_checksum_of_its_content_and_provenance_outside_it(
        store: Path) -> None:
    path = trial(store, 0)
    text = path.read_text()
    data = json.loads(text)
    assert data["format"] == TRIAL_FORMAT and list(data)[-2:] == ["sha256", "provenance"]
    content = {k: v for k, v in data.items() if k not in ("sha256", "provenance")}
    compact = json.dumps(content, separators=(",", ":")).encode()
    assert data["sha256"] == hashlib.sha256(compact).hexdigest()
    # the checksummed content is the deterministic trial: recomputed, it is the same text
    task = SPEC.tasks()[0]
    again = trial_text(task, run_trial(task.config(), task.seed))
    assert deterministic_text(text) == again and '"provenance"' not in again
    # provenance may change (it is not content); content may not
    rewrite(path, lambda d: d["provenance"].update(wall_seconds=123.0), rehash=False)
    assert Store.read(path).provenance["wall_seconds"] == 123.0  # type: ignore[index]
    rewrite(path, lambda d: d["rows"][1].__setitem__(1, 99.5), rehash=False)
    with pytest.raises(TrialFileError, match="checksum mismatch"):
        Store.read(path)


def test_provenance_records_versions_commit_platform_and_wall_time(store: Path) -> None:
    prov = json.loads(trial(store, 0).read_text())["provenance"]
    assert prov["patchsort"] == patchsort.__version__
    assert prov["python"] == platform.python_version()
    assert prov["platform"] == platform.platform()
    for lib in ("numpy", "pymunk", "numba"):
        assert prov[lib] == metadata.version(lib)
    assert isinstance(prov["wall_seconds"], float) and prov["wall_seconds"] > 0
    assert prov["finished_utc"].endswith("Z")
    if (ROOT / ".git").exists():
        assert prov["git_commit"] is None or len(prov["git_commit"]) == 40


@pytest.mark.skipif(not (ROOT / ".git").exists(), reason="not run from a git checkout")
def test_git_commit_is_the_checkouts_head_by_git_and_by_hand() -> None:
    head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True,
                          text=True, check=True).stdout.strip()
    assert git_commit(ROOT) == head
    assert _read_git_head(ROOT / ".git") == head


def test_git_commit_without_a_checkout_and_from_packed_refs(tmp_path: Path) -> None:
    assert git_commit(tmp_path) is None  # not a checkout
    sha = "0123456789abcdef0123456789abcdef01234567"
    git = tmp_path / "repo" / ".git"
    git.mkdir(parents=True)
    (git / "HEAD").write_text("ref: refs/heads/main\n")
    (git / "packed-refs").write_text(f"# pack-refs with: peeled\n{sha} refs/heads/main\n")
    assert _read_git_head(git) == sha
    assert git_commit(tmp_path / "repo") == sha  # git refuses this folder; read by hand
    (git / "HEAD").write_text(sha + "\n")  # a detached HEAD
    assert _read_git_head(git) == sha


def test_version_lines_count_environments_and_say_mixed() -> None:
    env = {"patchsort": "0.1.0", "git_commit": "a" * 40, "python": "3.11.7",
           "numpy": "2.0", "pymunk": "7.0", "numba": "0.60", "platform": "Linux"}
    lines = version_lines([env, {**env, "wall_seconds": 3.0}, None])
    assert lines == [
        "- patchsort 0.1.0, commit aaaaaaaaaaaa (python 3.11.7, numpy 2.0, pymunk 7.0, "
        "numba 0.60; Linux): 2 trials",
        "- an unknown patchsort version (legacy trial files: no provenance): 1 trial",
        "- **mixed**: these trials come from 2 patchsort versions (0.1.0 (2), unknown (1)); "
        "results of different versions may not be comparable"]
    assert not any("mixed" in line for line in version_lines([env, env]))


# ---- quarantine on resume and on report ----------------------------------------------------
def test_bad_files_are_quarantined_with_one_line_each_and_their_trials_rerun(
        store: Path, pristine: Path, capsys: pytest.CaptureFixture[str]) -> None:
    truncated, edited = trial(store, 0), trial(store, 1)
    truncated.write_bytes(truncated.read_bytes()[:500])  # a crash while the disk filled
    rewrite(edited, lambda d: d["rows"][2].__setitem__(1, 42.0), rehash=False)
    bad = {truncated.name: truncated.read_bytes(), edited.name: edited.read_bytes()}
    quarantine = store / "trials" / "quarantine"
    quarantine.mkdir()
    (quarantine / truncated.name).write_text("an earlier quarantined file\n")
    capsys.readouterr()
    counts = run_experiment(SPEC, store, workers=1, progress=False)
    assert counts == {"total": 3, "stored": 1, "ran": 2}
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 2
    assert lines[0].startswith(f"warning: {truncated}: not a valid trial file (not JSON: ")
    assert lines[0].endswith(f"moved to {quarantine / (truncated.stem + '.1.json')}, its "
                             "trial runs again")
    assert lines[1] == (f"warning: {edited}: not a valid trial file (checksum mismatch: its "
                        f"content changed after it was written); moved to "
                        f"{quarantine / edited.name}, its trial runs again")
    # never deleted, never overwritten
    assert (quarantine / truncated.name).read_text() == "an earlier quarantined file\n"
    assert (quarantine / (truncated.stem + ".1.json")).read_bytes() == bad[truncated.name]
    assert (quarantine / edited.name).read_bytes() == bad[edited.name]
    assert trial_bytes(store) == trial_bytes(pristine)  # recomputed, the same trials
    assert (store / "run.log").read_text().count("quarantined ") == 2


def test_reading_for_a_report_quarantines_a_bad_file_and_keeps_the_others(
        store: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``patchsort report`` reads the trials with ``Store.load``."""
    trial(store, 2).write_text('{"format": "patchsort-trial/2", "key": ')
    capsys.readouterr()
    assert [t.key for t in Store(store).load()] == KEYS[:2]
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith(f"warning: {trial(store, 2)}: not a valid "
                                               "trial file (not JSON")
    assert err[0].endswith("rerun the experiment to compute it again")
    assert (store / "trials" / "quarantine" / trial(store, 2).name).is_file()
    assert not trial(store, 2).exists()


# ---- verify ------------------------------------------------------------------------------
def test_verify_a_clean_store(store: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = verify(store, capsys)
    assert (code, err) == (0, "")
    assert out == [f"verify: {store}: 3 of 3 trials stored and checked; no problems"]


def _wall_friction(d: dict[str, Any]) -> None:
    friction = tomllib.loads(d["config_toml"])["table"]["wall_friction"]
    d["config_toml"] = d["config_toml"].replace(f"wall_friction = {friction!r}",
                                                f"wall_friction = {friction + 0.5!r}")


def _drop_last_row(d: dict[str, Any]) -> None:
    d["rows"].pop()


MUTATIONS: dict[str, tuple[Callable[[Path, Path], None], list[str]]] = {
    "truncated": (lambda p, _: p.write_bytes(p.read_bytes()[:-700]), ["not JSON: "]),
    "checksum": (lambda p, _: rewrite(p, lambda d: d["layouts"][0]["puck_xy"][0]
                                      .__setitem__(0, 1.25), rehash=False),
                 ["checksum mismatch: its content changed after it was written"]),
    "format": (lambda p, _: rewrite(p, lambda d: d.update(format="patchsort-trial/9")),
               ["unknown format 'patchsort-trial/9' (expected patchsort-trial/2 or "
                "patchsort-trial/1)"]),
    "rows": (lambda p, _: rewrite(p, _drop_last_row),
             ["rows incomplete: 3 rows ending at step 200.0, expected 4 rows from 0 to step "
              "300 every 100"]),
    "params": (lambda p, _: rewrite(p, lambda d: d["params"].update(robots=5)),
               ["params {'controller': 'wander', 'robots': 5}, expected {'controller': "
                "'wander', 'robots': 2}"]),
    "config": (lambda p, _: rewrite(p, _wall_friction),
               ["config differs from the experiment's (table.wall_friction: stored "]),
    "provenance": (lambda p, _: rewrite(p, lambda d: d.pop("provenance")),
                   ["no provenance block"]),
    "copied": (lambda p, other: p.write_bytes(other.read_bytes()),
               [f"holds key '{KEYS[0]}', not its name's '{KEYS[1]}'",
                "seed 0, expected 1",
                "config differs from the experiment's (experiment.seed: stored 0, "
                "expected 1)"]),
    "stray": (lambda p, _: shutil.copy(p, p.with_name("nosuch_r2_s0.json")),
              ["not a trial of this experiment (no task 'nosuch_r2_s0' in experiment.json)"]),
}


@pytest.mark.parametrize("name", list(MUTATIONS))
def test_verify_prints_one_line_per_problem_and_exits_1(
        name: str, store: Path, capsys: pytest.CaptureFixture[str]) -> None:
    mutate, expected = MUTATIONS[name]
    target = trial(store, 1)
    mutate(target, trial(store, 0))
    before = {p: p.read_bytes() for p in store.rglob("*") if p.is_file()}
    code, out, err = verify(store, capsys)
    assert (code, err) == (1, "")
    where = target.with_name("nosuch_r2_s0.json") if name == "stray" else target
    problems = [line for line in out[:-1] if not line.startswith("note: ")]
    assert len(problems) == len(expected), out
    for line, words in zip(problems, expected, strict=True):
        assert line.startswith(f"{where}: {words}"), line
    n = len(expected)
    assert out[-1].endswith(f"; {n} problem{'s' if n > 1 else ''}")
    assert {p: p.read_bytes() for p in store.rglob("*") if p.is_file()} == before  # read-only


@pytest.mark.parametrize("make, words", [
    ("missing", "not a folder"),
    ("file", "not a folder"),
    ("no manifest", "no experiment.json; not a patchsort results folder"),
    ("bad manifest", "experiment.json: not a valid manifest"),
])
def test_verify_bad_input_is_one_line_and_exit_2(
        make: str, words: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    folder = tmp_path / "x"
    if make == "file":
        folder.write_text("not a folder")
    elif make != "missing":
        folder.mkdir()
        if make == "bad manifest":
            (folder / "experiment.json").write_text("{ truncated")
    code, out, err = verify(folder, capsys)
    assert code == 2 and out == []
    assert err.count("\n") == 1 and err.startswith("error: ") and words in err


# ---- legacy files and versions -------------------------------------------------------------
def _to_legacy(path: Path) -> None:
    """The file as patchsort-trial/1 wrote it: the content alone, in that format."""
    rewrite(path, lambda d: (d.pop("sha256"), d.pop("provenance"),
                             d.update(format=LEGACY_FORMAT)), rehash=False)


def test_legacy_files_are_read_verified_with_a_note_and_reported_as_unknown(
        store: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for i in range(3):
        _to_legacy(trial(store, i))
    stored = Store.read(trial(store, 0))
    assert stored.format == LEGACY_FORMAT and stored.provenance is None
    code, out, _ = verify(store, capsys)
    assert code == 0 and out == [
        "note: 3 trial files in the legacy format patchsort-trial/1: no checksum and no "
        "provenance to check",
        f"verify: {store}: 3 of 3 trials stored and checked; no problems"]
    # resuming adds trials of a known version to trials of an unknown one: refused ...
    trial(store, 2).unlink()
    with pytest.raises(OutputError, match=r"holds trials of another patchsort version \(2 of "
                       r"an unknown version \(legacy files\)\)"):
        run_experiment(SPEC, store, workers=1, progress=False)
    assert not trial(store, 2).exists()
    # ... unless allowed; the report reads the legacy files and says the store is mixed
    run_experiment(SPEC, store, workers=1, progress=False, allow_mixed_versions=True)
    build_report(store)
    report = (store / "report.md").read_text()
    assert "- trials stored: 3 of 3" in report
    assert "- an unknown patchsort version (legacy trial files: no provenance): 2 trials" \
        in report
    assert f"- patchsort {patchsort.__version__}, " in report
    assert ("> **This store is mixed:** these trials come from 2 patchsort versions "
            f"({patchsort.__version__} (1), unknown (2))") in report


def test_resuming_into_another_version_is_refused_unless_allowed(
        store: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rewrite(trial(store, 0), lambda d: d["provenance"].update(patchsort="0.0.1"),
            rehash=False)  # provenance is outside the checksum: the file still checks
    trial(store, 2).unlink()
    res = subprocess.run([sys.executable, "-m", "patchsort.cli", *ARGS, "--out", str(store)],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and res.stdout == ""
    assert res.stderr == (f"error: --out: {store} holds trials of another patchsort version "
                          f"(1 of 0.0.1); this is patchsort {patchsort.__version__}; pass "
                          "--allow-mixed-versions to add trials anyway, or use another "
                          "folder\n")
    assert not trial(store, 2).exists()
    counts = run_experiment(SPEC, store, workers=1, progress=False, allow_mixed_versions=True)
    assert counts["ran"] == 1
    code, out, _ = verify(store, capsys)  # mixed is not damage: a note
    assert code == 0 and out[0] == ("note: the trials come from 2 patchsort versions (0.0.1: "
                                    f"1, {patchsort.__version__}: 2); report.md says the "
                                    "store is mixed")
    # nothing left to run: nothing is refused
    assert run_experiment(SPEC, store, workers=1, progress=False)["ran"] == 0


def test_a_worker_of_another_version_is_refused(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(sweep, "trial_provenance", lambda s: {"patchsort": "0.0.1"})
    with pytest.raises(OutputError, match=r"^a worker \(local\) runs patchsort 0.0.1, this is "
                       r"patchsort .*; install the same version there, or pass "
                       r"--allow-mixed-versions to store its trials anyway$"):
        run_experiment(SPEC, tmp_path / "r", workers=1, progress=False)
    assert not list((tmp_path / "r" / "trials").glob("*.json"))


@pytest.mark.parametrize("command", ["reproduce", "sweep"])
def test_allow_mixed_versions_flag_on_run_commands(command: str) -> None:
    args = build_parser(command).parse_args([command, "--out", "x", "--allow-mixed-versions"])
    assert args.allow_mixed_versions is True
    assert build_parser(command).parse_args([command, "--out", "x"]).allow_mixed_versions \
        is False


def test_readme_reliability_section_names_tests_that_exist() -> None:
    """Every promise in the README's Reliability section points at a test that exists."""
    import re

    text = (ROOT / "README.md").read_text()
    section = text.split("## Reliability", 1)[1].split("\n## ", 1)[0]
    refs = re.findall(r"`(tests/[\w/]+\.py)::(test_\w+)`", section)
    assert len(refs) >= 16
    for path, name in refs:
        source = (ROOT / path).read_text()
        assert re.search(rf"^def {name}\(", source, re.M), f"{path}::{name} not found"
