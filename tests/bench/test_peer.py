"""The Enki peer: its script shipped inside the package and standing alone (a built wheel holds
it; an installed wheel runs ``patchsort bench`` with it, slow), an interpreter with the
bindings found on PATH or in the system, the install command named when there is none, and the
real peer run when the bindings are installed."""

from __future__ import annotations

import ast
import os
import re
import shutil
import stat
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

import patchsort
from patchsort.bench import peer
from patchsort.bench.steps import Figure, enki_figure

ROOT = Path(__file__).resolve().parents[2]
#: where the package keeps the peer script, and its name inside a wheel
SCRIPT = Path(patchsort.__file__).resolve().parent.joinpath(*peer.SCRIPT_RESOURCE)
WHEEL_NAME = "/".join(("patchsort", *peer.SCRIPT_RESOURCE))
#: pins for the fresh venv's dependencies: the lock scripts/test installs from
LOCK = ROOT / "requirements" / "lock.txt"
INSTALL_LINE = f"install the Enki bindings with: {peer.INSTALL_COMMAND}"


def fake_python(folder: Path, imports: bool, output: str = "steps_per_s=123.5") -> Path:
    """A stand-in ``python3`` in ``folder``: ``-c CODE`` succeeds iff ``imports``; running a
    script prints ``output``."""
    folder.mkdir(parents=True, exist_ok=True)
    exe = folder / "python3"
    exe.write_text("#!/bin/sh\n"
                   f'if [ "$1" = "-c" ]; then exit {0 if imports else 1}; fi\n'
                   f'echo "enki robots=3 {output}"\n')
    exe.chmod(exe.stat().st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    return exe


@pytest.fixture
def no_system_python(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """The system interpreter is absent, so only the test's PATH counts."""
    monkeypatch.setattr(peer, "SYSTEM_PYTHON", str(tmp_path / "no" / "python3"))


def test_the_script_is_found_inside_the_package(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(peer.SCRIPT_ENV, raising=False)
    script = peer.enki_script()
    assert script is not None and script.resolve() == SCRIPT
    assert script.resolve().is_relative_to(Path(patchsort.__file__).resolve().parent)
    assert "import pyenki" in script.read_text()


def test_the_script_stands_alone() -> None:
    """It runs in the system python3, which has pyenki and not patchsort (nor numpy...)."""
    tree = ast.parse(SCRIPT.read_text(), str(SCRIPT))
    imported = {alias.name.split(".")[0] for node in ast.walk(tree)
                if isinstance(node, ast.Import) for alias in node.names}
    imported |= {node.module.split(".")[0] for node in ast.walk(tree)
                 if isinstance(node, ast.ImportFrom) and node.module}
    assert not any(isinstance(node, ast.ImportFrom) and node.level for node in ast.walk(tree))
    assert peer.ENKI_MODULE in imported
    assert imported - {peer.ENKI_MODULE} <= set(sys.stdlib_module_names)


def test_a_package_without_the_script_says_so(monkeypatch: pytest.MonkeyPatch,
                                              tmp_path: Path) -> None:
    monkeypatch.delenv(peer.SCRIPT_ENV, raising=False)
    monkeypatch.setattr(peer.resources, "files", lambda package: tmp_path)
    assert peer.packaged_script() is None and peer.enki_script() is None
    reason = peer.find_peer()
    assert isinstance(reason, str) and f"({WHEEL_NAME}) not found" in reason
    assert peer.SCRIPT_ENV in reason


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A wheel built from a copy of the checkout's sources with pip (build isolation: this
    venv's setuptools is older than pyproject's and has no ``wheel``, as for scripts/test's
    install). The copy keeps setuptools' build/ and egg-info out of the checkout, and a stale
    build/lib there from putting files that left src/ into the wheel."""
    src = tmp_path_factory.mktemp("source")
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(ROOT / name, src / name)
    shutil.copytree(ROOT / "src", src / "src",
                    ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    out = tmp_path_factory.mktemp("wheel")
    res = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet",
                          "--wheel-dir", str(out), str(src)],
                         capture_output=True, text=True, timeout=600, check=False)
    assert res.returncode == 0, res.stderr[-2000:]
    (found,) = out.glob("patchsort-*.whl")
    return found


def test_the_wheel_holds_the_script(wheel: Path) -> None:
    with zipfile.ZipFile(wheel) as whl:
        assert whl.read(WHEEL_NAME) == SCRIPT.read_bytes()


def test_the_wheel_has_the_source_version(wheel: Path) -> None:
    """pyproject.toml takes its version from ``patchsort/_version.py`` (checked here, on the
    wheel this module builds anyway, so setuptools is seen to read it)."""
    with zipfile.ZipFile(wheel) as whl:
        meta = whl.read(f"patchsort-{patchsort.__version__}.dist-info/METADATA").decode()
    assert f"\nVersion: {patchsort.__version__}\n" in meta


@pytest.mark.slow
def test_an_installed_wheel_runs_and_benches(wheel: Path, tmp_path: Path) -> None:
    """The wheel in a fresh venv, run from outside the checkout: ``run --steps 10`` and
    ``bench --quick`` exit 0, the installed package finds its own peer script, and bench
    gives the peer's figure or the command that installs the bindings."""
    env_dir = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(env_dir)], check=True, timeout=300)
    python, bin_dir = env_dir / "bin" / "python", env_dir / "bin"
    subprocess.run([str(python), "-m", "pip", "install", "--quiet", "-c", str(LOCK), str(wheel)],
                   check=True, timeout=1200)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", peer.SCRIPT_ENV)}
    env["PATH"] = os.pathsep.join((str(bin_dir), env.get("PATH", "")))
    work = tmp_path / "work"
    work.mkdir()

    def run(*args: str) -> subprocess.CompletedProcess[str]:
        res = subprocess.run(list(args), cwd=work, env=env, capture_output=True, text=True,
                             timeout=900, check=False)
        assert res.returncode == 0, res.stderr[-2000:]
        return res

    where = run(str(python), "-c", "import patchsort.bench.peer as p; print(p.enki_script())")
    script = Path(where.stdout.strip())
    assert script.is_file() and script.is_relative_to(env_dir), script
    run(str(bin_dir / "patchsort"), "run", "--steps", "10", "--out", str(work / "r"))
    assert (work / "r" / "metrics.csv").is_file()
    out = run(str(bin_dir / "patchsort"), "bench", "--quick").stdout
    if peer.enki_python(env["PATH"]) is None:
        assert "Enki peer: not measured (" in out and INSTALL_LINE in out, out
    else:
        assert re.search(r"^\| Enki peer \(.*?\| [0-9,.]+ \|", out, re.M), out
        assert "full SEEKER / Enki peer:" in out, out


def test_the_environment_names_another_script(monkeypatch: pytest.MonkeyPatch,
                                              tmp_path: Path) -> None:
    script = tmp_path / "my_peer.py"
    script.write_text("print('steps_per_s=1')\n")
    monkeypatch.setenv(peer.SCRIPT_ENV, str(script))
    assert peer.enki_script() == script
    monkeypatch.setenv(peer.SCRIPT_ENV, str(tmp_path / "missing.py"))
    assert peer.enki_script() is None
    assert "not found" in str(peer.find_peer())


def test_the_first_python_on_path_that_imports_enki_wins(tmp_path: Path,
                                                          no_system_python: None) -> None:
    without = fake_python(tmp_path / "a", imports=False)
    with_ = fake_python(tmp_path / "b", imports=True)
    also = fake_python(tmp_path / "c", imports=True)
    path = os.pathsep.join(str(p.parent) for p in (without, with_, also))
    assert peer.python_candidates(path) == [str(without), str(with_), str(also)]
    assert peer.enki_python(path) == str(with_)


def test_the_system_python_is_tried_after_path(tmp_path: Path,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    without = fake_python(tmp_path / "a", imports=False)
    system = fake_python(tmp_path / "usr" / "bin", imports=True)
    monkeypatch.setattr(peer, "SYSTEM_PYTHON", str(system))
    assert peer.python_candidates(str(without.parent)) == [str(without), str(system)]
    assert peer.enki_python(str(without.parent)) == str(system)


def test_links_and_non_executables_are_skipped(tmp_path: Path, no_system_python: None) -> None:
    real = fake_python(tmp_path / "real", imports=True)
    (tmp_path / "link").mkdir()
    (tmp_path / "link" / "python3").symlink_to(real)
    (tmp_path / "plain").mkdir()
    (tmp_path / "plain" / "python3").write_text("not a program")
    path = os.pathsep.join(str(tmp_path / d) for d in ("plain", "real", "link"))
    assert peer.python_candidates(path) == [str(real)]


def test_no_interpreter_names_the_install_command(tmp_path: Path, no_system_python: None,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    fake_python(tmp_path / "a", imports=False)
    monkeypatch.setenv("PATH", str(tmp_path / "a"))
    reason = peer.find_peer()
    assert isinstance(reason, str)
    assert "sudo apt-get install python3-enki2" in reason
    fig = Figure("enki", "steps/s")
    assert enki_figure(fig, 3, 100, 2) == reason and fig.values == []


def test_the_peer_runs_in_the_interpreter_found(tmp_path: Path, no_system_python: None,
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    fake_python(tmp_path / "a", imports=True, output="steps_per_s=812.25")
    monkeypatch.setenv("PATH", str(tmp_path / "a"))
    found = peer.find_peer()
    assert isinstance(found, peer.Peer) and found.python == str(tmp_path / "a" / "python3")
    fig = Figure("enki", "steps/s")
    assert enki_figure(fig, 3, 100, 2) is None and fig.values == [812.25, 812.25]


def test_a_peer_without_a_figure_is_an_error(tmp_path: Path) -> None:
    exe = fake_python(tmp_path / "a", imports=True, output="crashed")
    with pytest.raises(RuntimeError, match="Enki peer failed"):
        peer.run_peer(peer.Peer(SCRIPT, str(exe)), 3, 10)


def test_the_real_peer_runs_a_few_hundred_steps(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(peer.SCRIPT_ENV, raising=False)
    found = peer.find_peer()
    if isinstance(found, str):
        pytest.skip(f"Enki peer not runnable here: {found}")
    assert peer.run_peer(found, robots=3, steps=300, timeout=120) > 0
