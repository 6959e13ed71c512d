"""The config reference as a Markdown table, generated from the models themselves.

``python -m patchsort.commands.configdoc`` prints it; the README embeds it between markers and
a test checks that the README's copy is current, so the docs cannot drift from the code.

DESIGN: a command-line tool over the config models, not part of them: it lives with the
other commands (not a subcommand: only the README's maintainers need it), so the top of the
package keeps the contracts and ``config.py`` does not grow by a Markdown writer.
"""

from __future__ import annotations

import json
from typing import Any

from pydantic import BaseModel

from patchsort.config import Config

BEGIN = "<!-- config-reference:begin -->"
END = "<!-- config-reference:end -->"


def _rows(model: type[BaseModel], prefix: str) -> list[tuple[str, str, str]]:
    rows: list[tuple[str, str, str]] = []
    instance = model()
    for name, field in model.model_fields.items():
        value: Any = getattr(instance, name)
        dotted = f"{prefix}{name}"
        if isinstance(value, BaseModel):
            rows.extend(_rows(type(value), f"{dotted}."))
            continue
        default = json.dumps(value) if value is not None else "(derived / none)"
        rows.append((dotted, default, field.description or ""))
    return rows


def reference_table() -> str:
    """Every config field with its default and where the default comes from."""
    lines = ["| field | default | meaning and source |", "|---|---|---|"]
    for dotted, default, desc in _rows(Config, ""):
        lines.append(f"| `{dotted}` | `{default}` | {desc.replace('|', '/')} |")
    return "\n".join(lines)


def main() -> None:
    print(BEGIN)
    print(reference_table())
    print(END)


if __name__ == "__main__":
    main()
