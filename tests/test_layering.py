"""The package's layers, checked on the source: the physics engine stays inside world/, and
the controllers never reach for the camera (they see percepts and their config only)."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "patchsort"


def imported_modules(path: Path) -> set[str]:
    """Every module ``path`` imports, at any depth of its code (absolute names)."""
    tree = ast.parse(path.read_text(), str(path))
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
            found.update(f"{node.module}.{alias.name}" for alias in node.names)
    return found


def _imports(path: Path, package: str) -> bool:
    return any(m == package or m.startswith(package + ".") for m in imported_modules(path))


def test_the_scan_sees_imports_inside_functions(tmp_path: Path) -> None:
    src = tmp_path / "m.py"
    src.write_text("def f():\n    from patchsort.camera.model import camera_model\n"
                   "    import pymunk.batch\n")
    assert _imports(src, "patchsort.camera") and _imports(src, "pymunk")
    assert not _imports(src, "patchsort.cam")


def test_no_module_in_control_imports_the_camera() -> None:
    modules = sorted((PACKAGE / "control").glob("*.py"))
    assert len(modules) >= 5
    offenders = [p.name for p in modules if _imports(p, "patchsort.camera")]
    assert offenders == []


def test_only_world_imports_pymunk() -> None:
    files = [p for d in ("src", "tests", "benchmarks") for p in (ROOT / d).rglob("*.py")]
    world = PACKAGE / "world"
    offenders = [str(p.relative_to(ROOT)) for p in files
                 if world not in p.parents and _imports(p, "pymunk")]
    assert offenders == []
    assert _imports(world / "physics.py", "pymunk")  # the scan does find it where it is
