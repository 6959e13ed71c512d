"""Every file in examples/ runs, in the short mode its docstring declares.

An example declares it with one line of its module docstring::

    Short run: python examples/NAME.py --flag ...

which this test runs as a subprocess from the checkout root (this interpreter for
``python``). An example without that line fails: an example nobody runs stops working
unseen.
"""

from __future__ import annotations

import ast
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))
SHORT_RUN = re.compile(r"^\s*Short run:\s*(python\s+examples/\S+\.py\b.*?)\s*$", re.MULTILINE)


def short_run(path: Path) -> list[str]:
    """The declared short-mode command of an example, as argv (``python`` -> this one)."""
    doc = ast.get_docstring(ast.parse(path.read_text(), filename=str(path))) or ""
    found = SHORT_RUN.findall(doc)
    if len(found) != 1:
        pytest.fail(f"{path.name}: its docstring declares {len(found)} short runs, needs one "
                    f"line 'Short run: python examples/{path.name} ...' (what the suite runs)")
    argv = shlex.split(found[0])
    if argv[1] != f"examples/{path.name}":
        pytest.fail(f"{path.name}: its short run runs {argv[1]}, not itself")
    return [sys.executable, *argv[1:]]


def test_there_are_examples() -> None:
    assert EXAMPLES, "examples/ holds no .py file"


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_example_runs_in_its_short_mode(path: Path) -> None:
    argv = short_run(path)
    done = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, (f"{shlex.join(argv[1:])} exited {done.returncode}:\n"
                                  f"{done.stdout[-2000:]}\n{done.stderr[-4000:]}")


def test_an_example_without_a_short_run_fails(tmp_path: Path) -> None:
    bare = tmp_path / "bare.py"
    bare.write_text('"""An example that says nothing of how the suite runs it."""\n')
    with pytest.raises(pytest.fail.Exception, match="declares 0 short runs"):
        short_run(bare)
