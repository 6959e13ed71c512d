"""Where a trial was computed: software versions, the git commit, the platform, wall time.

A trial file's ``provenance`` block says which patchsort and which libraries produced it, so
that a store mixing two versions of the physics can say so (``report.md``) and a resumed
run can refuse to add trials of another version. The block is kept out of the trial's
checksummed content: wall times and platforms differ between runs that give the same
results (see ``patchsort.experiments.store``).

The environment part is read once per process (``environment()``), so a worker pays for
``git rev-parse`` once, not once per trial.
"""

from __future__ import annotations

import functools
import platform
import re
import subprocess
import time
from collections import Counter
from collections.abc import Iterable, Mapping
from importlib import metadata
from pathlib import Path
from typing import Any

from patchsort._version import __version__

#: libraries whose versions can change a trial's numbers
LIBRARIES = ("numpy", "pymunk", "numba")
#: the version label of trial files without a provenance block (format patchsort-trial/1)
UNKNOWN = "unknown"
_HEX40 = re.compile(r"^[0-9a-f]{40}$")


def _source_root() -> Path | None:
    """The checkout this patchsort is imported from (src layout), or None when installed."""
    here = Path(__file__).resolve()  # <root>/src/patchsort/experiments/provenance.py
    root = here.parents[3]
    if here.parents[2].name == "src" and (root / ".git").exists():
        return root
    return None


def _read_git_head(git: Path) -> str | None:
    """HEAD's commit read from a ``.git`` folder (or a worktree's ``.git`` file) by hand."""
    try:
        if git.is_file():  # a worktree: "gitdir: /path/to/repo/.git/worktrees/name"
            git = Path(git.read_text().split(":", 1)[1].strip())
        head = (git / "HEAD").read_text().strip()
        if not head.startswith("ref:"):
            return head if _HEX40.match(head) else None
        ref = head.split(":", 1)[1].strip()
        common = git / "commondir"
        base = (git / common.read_text().strip()).resolve() if common.is_file() else git
        for folder in (git, base):
            if (folder / ref).is_file():
                sha = (folder / ref).read_text().strip()
                return sha if _HEX40.match(sha) else None
        packed = base / "packed-refs"
        if packed.is_file():
            for line in packed.read_text().splitlines():
                if line.endswith(" " + ref) and _HEX40.match(line[:40]):
                    return line[:40]
    except (OSError, IndexError):
        pass
    return None


def git_commit(root: Path | None = None, timeout: float = 2.0) -> str | None:
    """The commit checked out at ``root`` (default: this patchsort's checkout); None when
    patchsort is not run from a git checkout or git cannot say within ``timeout`` seconds.

    ``git rev-parse HEAD`` first; reading ``.git`` by hand when git is missing or slow."""
    root = root or _source_root()
    if root is None or not (root / ".git").exists():
        return None
    try:
        out = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True,
                             text=True, timeout=timeout, check=False)
        sha = out.stdout.strip()
        if out.returncode == 0 and _HEX40.match(sha):
            return sha
    except (OSError, subprocess.SubprocessError):
        pass
    return _read_git_head(root / ".git")


def _version(name: str) -> str | None:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


@functools.cache
def environment() -> dict[str, str | None]:
    """This process's patchsort version, git commit, Python, library versions and platform."""
    env: dict[str, str | None] = {"patchsort": __version__, "git_commit": git_commit(),
                                  "python": platform.python_version()}
    env.update({name: _version(name) for name in LIBRARIES})
    env["platform"] = platform.platform()
    return env


def trial_provenance(wall_seconds: float | None) -> dict[str, Any]:
    """The provenance block of a trial that took ``wall_seconds`` (None: not measured, as for
    results made outside the runner) and ended now."""
    return {**environment(),
            "wall_seconds": None if wall_seconds is None else round(float(wall_seconds), 3),
            "finished_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}


def version_of(provenance: Mapping[str, Any] | None) -> str:
    """The patchsort version a trial was computed by (``UNKNOWN`` without provenance)."""
    if not provenance or not provenance.get("patchsort"):
        return UNKNOWN
    return str(provenance["patchsort"])


def _describe(env: tuple[tuple[str, Any], ...]) -> str:
    d = dict(env)
    if d.get("patchsort") is None:
        return "an unknown patchsort version (legacy trial files: no provenance)"
    commit = f", commit {str(d['git_commit'])[:12]}" if d.get("git_commit") else ""
    libs = ", ".join(f"{n} {d.get(n) or 'absent'}" for n in ("python", *LIBRARIES))
    return f"patchsort {d['patchsort']}{commit} ({libs}; {d.get('platform') or 'unknown'})"


def version_lines(provenances: Iterable[Mapping[str, Any] | None]) -> list[str]:
    """Markdown list lines: each distinct environment with its trial count (most first), and
    a **mixed** line when the trials come from more than one patchsort version."""
    keys = ("patchsort", "git_commit", "python", *LIBRARIES, "platform")
    groups: Counter[tuple[tuple[str, Any], ...]] = Counter()
    versions: Counter[str] = Counter()
    for prov in provenances:
        groups[tuple((k, (prov or {}).get(k)) for k in keys)] += 1
        versions[version_of(prov)] += 1
    ordered = sorted(groups.items(), key=lambda kv: (-kv[1], repr(kv[0])))
    lines = [f"- {_describe(env)}: {n} trial{'s' if n != 1 else ''}" for env, n in ordered]
    if len(versions) > 1:
        listed = ", ".join(f"{v} ({n})" for v, n in sorted(versions.items()))
        lines.append(f"- **mixed**: these trials come from {len(versions)} patchsort versions "
                     f"({listed}); results of different versions may not be comparable")
    return lines
