"""The package's layers, checked on the source: the physics engine stays inside world/, the
controllers never reach for the camera (they see percepts and their config only), and the
controller registry sits above the interface it names controllers by."""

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
    src.write_text("def f():\n    from patchsort.camera.calibration import thresholds\n"
                   "    import pymunk.batch\n")
    assert _imports(src, "patchsort.camera") and _imports(src, "pymunk")
    assert not _imports(src, "patchsort.cam")


def test_no_module_in_control_imports_the_camera() -> None:
    modules = sorted((PACKAGE / "control").glob("*.py"))
    assert len(modules) >= 5
    offenders = [p.name for p in modules if _imports(p, "patchsort.camera")]
    assert offenders == []


def test_nothing_in_control_below_the_registry_imports_it() -> None:
    """``base.py`` (the interface), ``controllers.py`` (the paper's behaviour lists),
    ``states.py`` (the baselines' state-machine base) and every other control module sit
    below ``registry.py``: the registry imports them or names them by strings, so none
    imports it (that was the import circle ``base.py`` once broke with a lazy import)."""
    control = PACKAGE / "control"
    below = [p for p in sorted(control.glob("*.py"))
             if p.name not in ("registry.py", "__init__.py")]
    assert {"base.py", "controllers.py", "states.py"} <= {p.name for p in below}
    offenders = [p.name for p in below if _imports(p, "patchsort.control.registry")]
    assert offenders == []
    assert _imports(control / "registry.py", "patchsort.control.base")


def test_the_baselines_share_the_state_machine_base() -> None:
    """bhd, probseek and cachecons build on ``control.states`` (its ``_enter``, state timer
    and percept check), so none keeps a copy of its own or an ``assert`` on the percept."""
    control = PACKAGE / "control"
    for name in ("bhd.py", "probseek.py", "cachecons.py"):
        path = control / name
        assert _imports(path, "patchsort.control.states"), name
        tree = ast.parse(path.read_text(), str(path))
        defined = {n.name for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)}
        assert not defined & {"_enter", "_start_turn", "checked"}, name
        asserted = {n.id for a in ast.walk(tree) if isinstance(a, ast.Assert)
                    for n in ast.walk(a.test) if isinstance(n, ast.Name)}
        assert "percept" not in asserted, name


def test_the_registry_names_built_ins_only_by_module_attr_strings() -> None:
    """Every built-in is a ``"module:attr"`` string in ``BUILTINS``, and the registry imports
    no baseline's module: a baseline is imported when its name is looked up."""
    from patchsort.control.registry import BUILTINS

    control = PACKAGE / "control"
    modules = {source.partition(":")[0] for source in BUILTINS.values()}
    for module in modules:
        assert (PACKAGE.parent / (module.replace(".", "/") + ".py")).is_file(), module
    baselines = modules - {"patchsort.control.controllers"}
    assert baselines and not any(_imports(control / "registry.py", m) for m in baselines)


def test_only_world_imports_pymunk() -> None:
    files = [p for d in ("src", "tests", "benchmarks") for p in (ROOT / d).rglob("*.py")]
    world = PACKAGE / "world"
    offenders = [str(p.relative_to(ROOT)) for p in files
                 if world not in p.parents and _imports(p, "pymunk")]
    assert offenders == []
    assert _imports(world / "physics.py", "pymunk")  # the scan does find it where it is
