"""One version: ``patchsort._version`` is the source pyproject.toml and the package read."""

from __future__ import annotations

import tomllib
from pathlib import Path

import patchsort
from patchsort import _version
from patchsort.experiments import provenance

ROOT = Path(__file__).resolve().parents[1]


def test_pyproject_reads_the_version_from_the_module() -> None:
    """No second copy in pyproject.toml that could drift from the code's."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "version" not in project["project"]
    assert "version" in project["project"]["dynamic"]
    attr = project["tool"]["setuptools"]["dynamic"]["version"]["attr"]
    assert attr == "patchsort._version.__version__"


def test_the_package_and_provenance_report_it() -> None:
    assert patchsort.__version__ == _version.__version__
    assert provenance.environment()["patchsort"] == _version.__version__
