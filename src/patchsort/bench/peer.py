"""Finding and running the Enki peer benchmark (``patchsort/data/enki_peer.py``).

The peer is a small program of the project's that builds a world like the paper's in Enki,
a C++ robot simulator, and prints its steps per second. Enki's Python bindings (the module
``pyenki``, Debian's ``python3-enki2``) live in the system Python, not in the project's
virtualenv, so the peer runs in another interpreter: the first ``python3`` on ``PATH`` that
imports ``pyenki``, else ``/usr/bin/python3``. When none does, ``patchsort bench`` says
exactly what to install instead of measuring nothing in silence.

The script ships inside the package as package data, found with ``importlib.resources``, so a
checkout and an installed wheel both have it; it imports nothing of patchsort, since the
interpreter that runs it has pyenki and not this package.
"""

from __future__ import annotations

import os
import re
import subprocess
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

#: the Enki bindings' module, as the peer script imports it
ENKI_MODULE = "pyenki"
#: the Debian package that installs it for the system Python
ENKI_PACKAGE = "python3-enki2"
INSTALL_COMMAND = f"sudo apt-get install {ENKI_PACKAGE}"
SYSTEM_PYTHON = "/usr/bin/python3"
#: the peer script inside the package, as folders and file name under ``patchsort``
SCRIPT_RESOURCE = ("data", "enki_peer.py")
#: environment variable naming another peer script (a copy being edited, or for an install
#: whose package is not files on disk)
SCRIPT_ENV = "PATCHSORT_ENKI_PEER"
#: seconds a probe ``python3 -c 'import pyenki'`` may take
PROBE_TIMEOUT = 30.0


@dataclass(frozen=True)
class Peer:
    """A runnable Enki peer: the script and an interpreter that imports the bindings."""

    script: Path
    python: str


def packaged_script() -> Path | None:
    """The peer script the package ships, if it is a file on disk (a checkout, an installed
    wheel); None when it is missing or inside a zip, which another interpreter cannot run."""
    script = resources.files("patchsort").joinpath(*SCRIPT_RESOURCE)
    return script if isinstance(script, Path) and script.is_file() else None


def enki_script() -> Path | None:
    """The peer script: ``$PATCHSORT_ENKI_PEER`` if set, else the one the package ships
    (``packaged_script``); None when the one chosen is not a file."""
    env = os.environ.get(SCRIPT_ENV)
    if env:
        return Path(env) if Path(env).is_file() else None
    return packaged_script()


def python_candidates(path: str | None = None) -> list[str]:
    """Every ``python3`` on ``path`` (default ``$PATH``) in order, then the system python,
    each once (by resolved file, so a link to one already listed is skipped)."""
    dirs = (os.environ.get("PATH", "") if path is None else path).split(os.pathsep)
    found: list[str] = []
    seen: set[Path] = set()
    for exe in [os.path.join(d, "python3") for d in dirs if d] + [SYSTEM_PYTHON]:
        if not (os.path.isfile(exe) and os.access(exe, os.X_OK)):
            continue
        key = Path(exe).resolve()
        if key not in seen:
            seen.add(key)
            found.append(exe)
    return found


def imports_enki(python: str) -> bool:
    """Whether ``python -c 'import pyenki'`` succeeds (in a clean process, in time)."""
    try:
        res = subprocess.run([python, "-c", f"import {ENKI_MODULE}"], capture_output=True,
                             timeout=PROBE_TIMEOUT, check=False)
    except (OSError, subprocess.TimeoutExpired):
        return False
    return res.returncode == 0


def enki_python(path: str | None = None) -> str | None:
    """The first candidate interpreter (``python_candidates``) that imports the bindings."""
    return next((py for py in python_candidates(path) if imports_enki(py)), None)


def find_peer(path: str | None = None) -> Peer | str:
    """The peer to run, or one line saying why there is none and what to do about it."""
    script = enki_script()
    if script is None:
        env = os.environ.get(SCRIPT_ENV)
        where = f"{SCRIPT_ENV}={env}" if env else "patchsort/" + "/".join(SCRIPT_RESOURCE)
        return f"the Enki peer script ({where}) not found; set {SCRIPT_ENV} to a copy of it"
    python = enki_python(path)
    if python is None:
        return (f"no python3 on PATH nor {SYSTEM_PYTHON} imports {ENKI_MODULE}; install the "
                f"Enki bindings with: {INSTALL_COMMAND}")
    return Peer(script, python)


def run_peer(peer: Peer, robots: int, steps: int, timeout: float = 600.0) -> float:
    """Run the peer for ``steps`` steps with ``robots`` robots; its steps per second.

    Raises:
        RuntimeError: the peer failed or printed no figure (its last error line is kept).
    """
    cmd = [peer.python, str(peer.script), "--robots", str(robots), "--steps", str(steps)]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False)
    match = re.search(r"steps_per_s=([0-9.]+)", res.stdout)
    if res.returncode != 0 or match is None:
        last = (res.stderr.strip().splitlines() or ["no output"])[-1]
        raise RuntimeError(f"the Enki peer failed (exit {res.returncode}): {last}")
    return float(match.group(1))
