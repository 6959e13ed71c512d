"""Writing a trial's results: atomic files, deterministic text.

Every file is written to a temporary name in the same folder and renamed into place, so a
reader (or a resumed run) never sees half a file.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any


class OutputError(ValueError):
    """A user-facing problem with an output folder."""


class RunError(RuntimeError):
    """A run that could not finish for a reason outside the user's input (workers that keep
    dying): one line, exit status 1; the trials that finished are saved."""


def atomic_write(path: Path, data: str | bytes) -> None:
    """Write ``data`` to ``path`` so that it appears whole or not at all.

    Text is written with ``\n`` line ends on every platform, bytes as they are. The
    temporary file is ``.<name>.*.tmp`` in the same folder (the store's clean-up and
    ``verify`` look for that pattern).
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        if isinstance(data, str):
            with os.fdopen(fd, "w", newline="\n") as fh:
                fh.write(data)
        else:
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes 0600; give the usual permissions
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _read_umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


#: read once at import: os.umask can only be read by setting it, which races with threads
_UMASK = _read_umask()


def fmt(value: float) -> str:
    """A number as text, the same on every machine: integers bare, others to 10 digits."""
    v = float(value)
    return str(int(v)) if v.is_integer() else f"{v:.10g}"


def csv_text(columns: Sequence[str], rows: Sequence[Sequence[float]]) -> str:
    lines = [",".join(columns)] + [",".join(fmt(v) for v in row) for row in rows]
    return "\n".join(lines) + "\n"


def json_text(data: Any) -> str:
    return json.dumps(data, indent=1, sort_keys=False) + "\n"


def prepare_out_dir(out: Path, force: bool, flag: str = "--out") -> None:
    """Create ``out``; refuse a non-empty folder unless ``force`` (nothing is overwritten)."""
    if out.exists() and not out.is_dir():
        raise OutputError(f"{flag}: {out} exists and is not a folder")
    if out.is_dir() and any(out.iterdir()) and not force:
        raise OutputError(f"{flag}: {out} is not empty; choose another folder or pass --force "
                          "to overwrite its files")
    out.mkdir(parents=True, exist_ok=True)
