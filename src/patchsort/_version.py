"""The package's version, the one source of it.

DESIGN: a module of its own, importing nothing, so that the code that records or compares
versions (provenance, the store, the sweep's worker check) imports it at the top without
importing ``patchsort/__init__`` (which imports ``Simulation`` and the world). pyproject.toml
reads the version from here (``[tool.setuptools.dynamic]``), so the wheel's metadata and
``patchsort.__version__`` cannot disagree. Not ``importlib.metadata``: that reports whatever
distribution is installed, which in a checkout run from its sources (``PYTHONPATH=src``, an
editable install of another worktree, one not reinstalled since a bump) is not the code
running, and a store must record the code that made its trials.
"""

from __future__ import annotations

__version__ = "0.1.0"
