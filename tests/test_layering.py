"""The package's layers, checked on the source: the physics engine stays inside world/, the
controllers never reach for the camera (they see percepts and their config only), the
ground floor (labels, local map, percept) imports nothing above it, and camera/ is a stack
of modules each importing only those below it (no circles, none upward)."""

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


def _patchsort_modules(path: Path) -> set[str]:
    """The package's modules ``path`` imports (``patchsort.x.y``; ``from patchsort.camera
    import measure`` counts as ``patchsort.camera.measure``)."""
    found = {m for m in imported_modules(path) if m == "patchsort" or m.startswith("patchsort.")}
    return {m for m in found if _module_path(m) is not None}


def _module_path(module: str) -> Path | None:
    """The source file of a package module, or None (a name imported from a module)."""
    rel = Path(*module.split(".")[1:])
    for path in (PACKAGE / rel.with_suffix(".py"), PACKAGE / rel / "__init__.py"):
        if path.is_file():
            return path
    return None


def _imports(path: Path, package: str) -> bool:
    return any(m == package or m.startswith(package + ".") for m in imported_modules(path))


def test_the_scan_sees_imports_inside_functions(tmp_path: Path) -> None:
    src = tmp_path / "m.py"
    src.write_text("def f():\n    from patchsort.camera.cache import camera_for\n"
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


GROUND_FLOOR = ("labels", "localmap", "percept")
#: camera/ from the bottom up (as its ``__init__`` lists them): each imports only those before
CAMERA_LAYERS = ("lens", "calibration", "measure", "render_tables", "render", "thresholds",
                 "puck_area", "occupancy", "cache", "sensor")
#: what camera/ may import of the rest of the package: everything below the camera
BELOW_CAMERA = ("patchsort.config", "patchsort.world", *(f"patchsort.{m}" for m in GROUND_FLOOR))


def test_the_ground_floor_imports_only_the_ground_floor() -> None:
    allowed = {f"patchsort.{m}" for m in GROUND_FLOOR}
    offenders = {m: sorted(_patchsort_modules(PACKAGE / f"{m}.py") - allowed)
                 for m in GROUND_FLOOR}
    assert offenders == {m: [] for m in GROUND_FLOOR}


def test_camera_modules_import_only_the_layers_below_them() -> None:
    """At any depth of the code, so an import inside a function cannot hide a circle (as
    calibration -> thresholds and puck_area -> vision once did)."""
    modules = sorted(p.stem for p in (PACKAGE / "camera").glob("*.py") if p.stem != "__init__")
    assert sorted(CAMERA_LAYERS) == modules  # a new module takes its place in the stack
    offenders = []
    for k, name in enumerate(CAMERA_LAYERS):
        below = {f"patchsort.camera.{m}" for m in CAMERA_LAYERS[:k]} | {"patchsort.camera"}
        for m in _patchsort_modules(PACKAGE / "camera" / f"{name}.py"):
            if m not in below and not any(m == b or m.startswith(b + ".") for b in BELOW_CAMERA):
                offenders.append(f"{name} imports {m}")
    assert offenders == []


def _module_level_names(tree: ast.Module) -> list[tuple[str, ast.expr | None]]:
    out: list[tuple[str, ast.expr | None]] = []
    for node in tree.body:
        if isinstance(node, ast.Assign):
            for target in node.targets:
                elts = target.elts if isinstance(target, ast.Tuple) else [target]
                out += [(t.id, node.value) for t in elts if isinstance(t, ast.Name)]
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            out.append((node.target.id, node.value))
    return out


def test_the_label_codes_are_defined_once() -> None:
    """A pixel's label and a local-map cell share one set of codes (``patchsort.labels``):
    no other module gives FLOOR, WALL, ROBOT, MASKED or PUCK0 a value of its own."""
    codes = {"FLOOR", "WALL", "ROBOT", "MASKED", "PUCK0"}
    offenders = [f"{p.relative_to(PACKAGE)}: {name}" for p in sorted(PACKAGE.rglob("*.py"))
                 if p != PACKAGE / "labels.py"
                 for name, _ in _module_level_names(ast.parse(p.read_text())) if name in codes]
    assert offenders == []


def test_camera_keeps_no_module_level_dicts() -> None:
    """The camera's derived objects are cached in one place, ``camera.cache``'s bounded
    cache of ``Camera`` objects; a module-level dict is where an unbounded cache would hide."""
    offenders = [f"{p.name}: {name}" for p in sorted((PACKAGE / "camera").glob("*.py"))
                 for name, value in _module_level_names(ast.parse(p.read_text()))
                 if isinstance(value, ast.Dict | ast.DictComp)
                 or (isinstance(value, ast.Call) and isinstance(value.func, ast.Name)
                     and value.func.id in {"dict", "OrderedDict", "defaultdict"})]
    assert offenders == []
