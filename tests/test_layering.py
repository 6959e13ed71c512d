"""The package's layers, checked on the source: the physics engine stays inside world/, the
controllers never reach for the camera (they see percepts and their config only), the
controller registry sits above the interface it names controllers by, the experiment
engine never reaches up to the commands or the reports that read its stores, reports read
stores and import no other report, and the experiment, report, drawing and command
modules sit on no import circle, the ground floor (labels, local map, percept) imports
nothing above it, and camera/ is a stack of modules each importing only those below it."""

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


def module_name(path: Path) -> str:
    """``src/patchsort/a/b.py`` -> ``patchsort.a.b`` (a package's ``__init__`` -> its name)."""
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def package_graph() -> dict[str, set[str]]:
    """Every module of the package -> the package's modules it imports (at any depth)."""
    paths = {module_name(p): p for p in PACKAGE.rglob("*.py")}
    return {name: {m for m in imported_modules(p) if m in paths} - {name}
            for name, p in paths.items()}


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The import circles of ``graph``: its strongly connected parts of two or more modules
    (Tarjan's algorithm), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            part = []
            while True:
                w = stack.pop()
                part.append(w)
                if w == v:
                    break
            if len(part) > 1:
                out.append(sorted(part))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def _in(module: str, *packages: str) -> bool:
    return any(module == p or module.startswith(p + ".") for p in packages)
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
    files = [p for d in ("src", "tests", "benchmarks", "studies", "examples")
             for p in (ROOT / d).rglob("*.py")]
    world = PACKAGE / "world"
    offenders = [str(p.relative_to(ROOT)) for p in files
                 if world not in p.parents and _imports(p, "pymunk")]
    assert offenders == []
    assert _imports(world / "physics.py", "pymunk")  # the scan does find it where it is


def test_the_circle_finder_finds_circles() -> None:
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}, "e": set()}
    assert circles(graph) == [["a", "b", "c"]]
    assert circles({"a": {"b"}, "b": set()}) == []


def test_the_experiment_engine_imports_no_command_report_or_drawing() -> None:
    """experiments/ runs trials and keeps stores; the commands build reports from them."""
    modules = sorted((PACKAGE / "experiments").glob("*.py"))
    assert len(modules) >= 10
    upward = ("patchsort.commands", "patchsort.cli", "patchsort.reports", "patchsort.draw")
    offenders = [f"{p.name} -> {m}" for p in modules for m in sorted(imported_modules(p))
                 if _in(m, *upward)]
    assert offenders == []


def test_only_commands_build_reports() -> None:
    graph = package_graph()
    importers = sorted(m for m, deps in graph.items() if not _in(m, "patchsort.reports")
                       and any(_in(d, "patchsort.reports") for d in deps))
    assert importers and all(_in(m, "patchsort.commands") for m in importers), importers


def test_reports_read_stores_and_import_no_other_report() -> None:
    """A report reads stored trials (no simulation, no runner) and shares only
    reports.common; reports.build alone knows every report."""
    graph = package_graph()
    reports = sorted(m for m in graph if _in(m, "patchsort.reports"))
    assert {"patchsort.reports.paper", "patchsort.reports.compare",
            "patchsort.reports.stability", "patchsort.reports.common"} <= set(reports)
    running = ("patchsort.simulation", "patchsort.experiments.runner",
               "patchsort.experiments.sweep", "patchsort.commands")
    shared = {"patchsort.reports", "patchsort.reports.common"}
    for name in reports:
        deps = graph[name]
        assert not [d for d in deps if _in(d, *running)], name
        if name != "patchsort.reports.build":
            assert {d for d in deps if _in(d, "patchsort.reports")} <= shared, name


def test_no_import_circle_through_experiments_reports_draw_or_commands() -> None:
    """Counting imports inside functions too: a lazy import is still a circle."""
    mine = ("patchsort.experiments", "patchsort.reports", "patchsort.draw",
            "patchsort.commands", "patchsort.cli")
    found = [c for c in circles(package_graph()) if any(_in(m, *mine) for m in c)]
    assert found == []


GROUND_FLOOR = ("labels", "localmap", "percept")
#: camera/ from the bottom up (as its ``__init__`` lists them): each imports only those before
CAMERA_LAYERS = ("threads", "lens", "zones", "calibration", "measure", "render_tables", "render",
                 "look", "thresholds", "puck_area", "occupancy", "cache", "facts", "segment",
                 "sensor")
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


#: the package's layers, bottom first: a module imports only from its own layer or below.
#: The ground floor holds the contracts everything shares (the config, the label codes, the
#: percept and local-map data, the metrics, layouts and output folders); the package's own
#: ``__init__`` is a facade over the simulation.
LAYERS: tuple[frozenset[str], ...] = tuple(frozenset(layer) for layer in (
    {"_version", "config", "labels", "percept", "localmap", "metrics", "layouts", "outputs"},
    {"world"},
    {"camera"},
    {"control"},
    {"simulation", ""},
    {"experiments"},
    {"draw"},
    {"reports"},
    {"env"},
    {"robot"},  # off the simulator: sources, drivers, the loop over camera/ and control/
    {"bench"},
    {"commands", "cli", "__main__"},  # the command line (bench --video times `run` through it)
))


def layer_of(module: str) -> int:
    """The layer of ``patchsort.<part>...`` by its first part (``""``: the package itself)."""
    part = module.split(".")[1] if "." in module else ""
    found = [i for i, layer in enumerate(LAYERS) if part in layer]
    assert found, f"{module}: in no layer of LAYERS (add it where it belongs)"
    return found[0]


def test_the_top_of_the_package_holds_only_the_ground_floor_the_simulation_and_the_cli() -> None:
    loose = {p.stem for p in PACKAGE.glob("*.py")} - {"__init__"}
    assert loose <= LAYERS[0] | {"simulation", "cli", "__main__"}, sorted(loose)


def test_no_module_imports_from_a_layer_above_its_own() -> None:
    """Imports inside functions count: a lazy import upward is still upward."""
    graph = package_graph()
    upward = [f"{m} -> {d}" for m, deps in sorted(graph.items()) for d in sorted(deps)
              if layer_of(d) > layer_of(m)]
    assert upward == []


def test_the_package_has_no_import_circle() -> None:
    assert circles(package_graph()) == []
