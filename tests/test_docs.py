"""The README matches the code: config reference current, quick-start commands wired to CI."""

from __future__ import annotations

from pathlib import Path

from patchsort.commands.configdoc import BEGIN, END, reference_table

ROOT = Path(__file__).resolve().parents[1]


def test_readme_config_reference_is_current() -> None:
    text = (ROOT / "README.md").read_text()
    inside = text.split(BEGIN, 1)[1].split(END, 1)[0].strip()
    assert inside == reference_table(), ("run: python -m patchsort.commands.configdoc, "
                                         "paste into README")


def test_ci_runs_the_readme_test_command() -> None:
    readme = (ROOT / "README.md").read_text()
    assert "scripts/test " in readme and "scripts/reproduce " in readme
    assert "bash scripts/test" in (ROOT / ".ci" / "run").read_text()
