"""``patchsort evolve``: the same seeds give the same generations bit for bit, a run killed
with SIGKILL resumes to the genomes of an uninterrupted run, and bad input is one line."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from patchsort.cli import main
from patchsort.control.evolved import load_genome
from patchsort.experiments.evolve import trial_fitness
from patchsort.experiments.store import deterministic_text

#: a tiny run: 4 genomes x 1 seed of 120 steps with 2 robots per generation
TINY = ["evolve", "--population", "4", "--seeds", "1", "--steps", "120", "--robots", "2",
        "--workers", "1", "--quiet"]


def evolve(out: Path, generations: int, *extra: str) -> int:
    return main([*TINY, "--generations", str(generations), "--out", str(out), *extra])


def results(out: Path) -> dict[str, str]:
    """Every file a run leaves, trial files without their provenance (times, hosts)."""
    files = {}
    for p in sorted(out.rglob("*")):
        if p.is_file() and p.name not in ("run.log", ".lock"):
            text = p.read_text()
            is_trial = p.parent.name == "trials" and p.suffix == ".json"
            files[str(p.relative_to(out))] = deterministic_text(text) if is_trial else text
    return files


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """An uninterrupted run of 3 generations."""
    out = tmp_path_factory.mktemp("evolve") / "whole"
    assert evolve(out, 3) == 0
    return out


def test_a_run_writes_its_generations_and_best_genome(reference: Path) -> None:
    gens = [json.loads((reference / "generations" / f"{g:04d}.json").read_text())
            for g in range(3)]
    assert [len(g["genomes"]) for g in gens] == [4, 4, 4]
    assert gens[0]["genomes"] != gens[1]["genomes"]  # CMA-ES moved on
    for g in gens:
        assert g["best_fitness"] == max(g["fitness"])
        assert g["mean_fitness"] == pytest.approx(np.mean(g["fitness"]))
    best = load_genome(reference / "best.json")
    top = max(gens, key=lambda g: g["best_fitness"])
    assert list(best.weights) == top["genomes"][top["best"]]
    assert best.provenance["generation"] == top["generation"]
    assert best.provenance["fitness"] == top["best_fitness"]
    assert len(list((reference / "trials" / "0002" / "trials").glob("*.json"))) == 4


def test_verify_checks_a_generations_store(reference: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    capsys.readouterr()
    assert main(["verify", str(reference / "trials" / "0001")]) == 0
    assert "4 of 4 trials stored and checked; no problems" in capsys.readouterr().out


def test_same_seeds_give_bit_identical_generations(reference: Path, tmp_path: Path) -> None:
    np.random.seed(12345)  # numpy's global generator is no input of the run
    assert evolve(tmp_path / "again", 3) == 0
    assert results(tmp_path / "again") == results(reference)
    assert evolve(tmp_path / "other", 1, "--seed", "7") == 0
    a = json.loads((tmp_path / "other" / "generations" / "0000.json").read_text())
    b = json.loads((reference / "generations" / "0000.json").read_text())
    assert a["genomes"] != b["genomes"]  # the config seed seeds CMA-ES


def test_a_raised_generation_bound_continues_the_same_run(reference: Path,
                                                          tmp_path: Path) -> None:
    out = tmp_path / "stepwise"
    assert evolve(out, 1) == 0
    assert not (out / "generations" / "0001.json").exists()
    assert evolve(out, 3) == 0
    assert results(out) == results(reference)


def test_a_killed_run_resumes_to_the_genomes_of_an_uninterrupted_one(reference: Path,
                                                                     tmp_path: Path) -> None:
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "patchsort.cli", *TINY, "--generations",
                             "3", "--out", str(out)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, start_new_session=True)
    # kill mid-generation: generation 0 stored and a trial of generation 1 too
    started = out / "trials" / "0001" / "trials"
    deadline = time.monotonic() + 60
    while not (started.is_dir() and any(started.glob("*.json"))):
        if proc.poll() is not None or time.monotonic() > deadline:
            pytest.fail(f"run ended before it could be killed: {proc.communicate()}")
        time.sleep(0.01)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert (out / "generations" / "0000.json").exists()
    assert not (out / "generations" / "0001.json").exists()
    assert evolve(out, 3) == 0
    assert results(out) == results(reference)


def test_other_settings_on_a_run_folder_are_refused(reference: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    before = results(reference)
    capsys.readouterr()
    assert evolve(reference, 3, "--sigma0", "0.3") == 2
    err = capsys.readouterr().err
    assert err == (f"error: --out: {reference} holds another evolve run (sigma0: stored 0.5, "
                   "now 0.3); use another folder\n")
    assert main([*TINY, "--generations", "3", "--out", str(reference), "--set",
                 "pucks.per_colour=5"]) == 2
    assert "(pucks.per_colour: stored 10, now 5)" in capsys.readouterr().err
    assert results(reference) == before


def test_a_replay_that_differs_is_refused(reference: Path, tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "tampered"
    assert evolve(out, 1) == 0
    path = out / "generations" / "0000.json"
    data = json.loads(path.read_text())
    data["genomes"][0][0] += 1e-12
    path.write_text(json.dumps(data))
    capsys.readouterr()
    assert evolve(out, 2) == 2
    err = capsys.readouterr().err
    assert "its genomes are not what CMA-ES asks when the run is replayed" in err
    assert err.count("\n") == 1
    assert not (out / "generations" / "0001.json").exists()


@pytest.mark.parametrize(("flags", "message"), [
    (["--fitness", "best"], "--fitness: 'best' is not a fitness measure (choose from twc, end)"),
    (["--population", "1"], "--population: must be a whole number from 2 to 1000"),
    (["--sigma0", "0"], "--sigma0: must be a number > 0 and <= 10"),
    (["--hidden", "65"], "--hidden: must be a whole number from 0 to 64"),
    (["--set", "robots.count=3"], "--set robots.count: set by --robots in evolve"),
    (["--workers", "0"], "--workers: must be a whole number from 1 to 1024"),
])
def test_bad_flags_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                flags: list[str], message: str) -> None:
    out = tmp_path / "bad"
    assert main([*TINY, "--out", str(out), *flags]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {message}") and err.count("\n") == 1, err
    assert not out.exists()


def test_a_folder_of_other_files_is_refused(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "notes.txt").write_text("mine")
    assert evolve(tmp_path, 1) == 2
    assert "holds other files (notes.txt)" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


def test_fitness_measures() -> None:
    columns = ("step", "completion")
    rows = ((0.0, 20.0), (100.0, 30.0), (200.0, 60.0), (300.0, 50.0))
    # the authors' time-weighted completion: sum step x completion / sum step
    assert trial_fitness(columns, rows, "twc") == pytest.approx(
        (100 * 30 + 200 * 60 + 300 * 50) / 600)
    assert trial_fitness(columns, rows, "end") == 50.0


def test_the_readme_commands_run_as_shown(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                          monkeypatch: pytest.MonkeyPatch) -> None:
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    block = readme.split("## Evolving a controller", 1)[1].split("```bash\n", 1)[1]
    block = block.split("```", 1)[0].replace("\\\n", " ")
    monkeypatch.chdir(tmp_path)
    lines = [line.strip() for line in block.splitlines() if line.strip()]
    for command, shown in zip(lines[::2], lines[1::2], strict=True):
        argv = command.split()[1:]
        assert argv[0] in ("evolve", "run")
        assert main([*argv, "--quiet"]) == 0
        assert capsys.readouterr().out.strip() == shown.removeprefix("# ")
