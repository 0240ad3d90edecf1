"""The packages' rooms point one way: no import cycle in ``app/``,
``controller/``, ``benchmarks/`` or ``studies/``, counting every import
(module level, function-local, relative); ``controller/`` imports nothing
from ``app/``, viser or threading; the installed packages (``app/``,
``controller/``) never import playwright.

The graph is read from the source with ``ast``, not by importing: a cycle
hidden behind a function-local import is still a cycle."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("app", "controller", "benchmarks", "studies")


def module_files() -> dict[str, Path]:
    """Every module of the packages by dotted name (a package is its ``__init__``)."""
    modules = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            modules[".".join(parts)] = path
    return modules


def imported_modules(path: Path, name: str, files) -> set[str]:
    """The modules of ``files`` that ``path`` (module ``name``) imports
    anywhere in its body, relative imports resolved. ``from pkg import mod``
    reaches ``pkg.mod``; ``from pkg import function`` reaches ``pkg`` (its
    ``__init__``); ``import a.b`` reaches ``a.b``. Names outside ``files``
    (numpy, viser, ...) are kept as written, for the controller's check."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            source = node.module or ""
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                source = ".".join(base + ([node.module] if node.module else []))
            for alias in node.names:
                found.add(f"{source}.{alias.name}" if f"{source}.{alias.name}" in files
                          else source)
    found.discard(name)
    return found


def import_graph() -> dict[str, set[str]]:
    """Module -> the modules of ``PACKAGES`` that importing it runs.

    Importing ``app.runtime.recording`` first runs ``app/runtime/__init__``:
    the edge goes to each package on the way too, except the importer's own
    packages (already running when it is imported)."""
    files = module_files()
    graph = {}
    for name, path in files.items():
        own = _packages_of(name)
        graph[name] = {p for m in imported_modules(path, name, files) if m in files
                       for p in _packages_of(m) + [m] if p not in own and p != name}
    return graph


def _packages_of(name: str) -> list[str]:
    """``app.runtime.recording`` -> ``["app", "app.runtime"]``."""
    parts = name.split(".")
    return [".".join(parts[:i]) for i in range(1, len(parts))]


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle as ``[a, b, ..., a]``, or None (iterative depth-first search)."""
    state = {}  # 1: on the current path, 2: done
    for start in sorted(graph):
        if state.get(start):
            continue
        path, stack = [start], [iter(sorted(graph[start]))]
        state[start] = 1
        while stack:
            nxt = next(stack[-1], None)
            if nxt is None:
                state[path.pop()] = 2
                stack.pop()
            elif state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            elif not state.get(nxt):
                state[nxt] = 1
                path.append(nxt)
                stack.append(iter(sorted(graph[nxt])))
    return None


def test_the_graph_sees_function_local_and_relative_imports():
    graph = import_graph()
    # function-local, in the command line's dispatch
    assert "app.dashboard" in graph["app.cli._main"]
    # relative, at module level
    assert "app.runtime.loop" in graph["app.runtime"]
    assert "app.plant.parameters" in graph["app.plant"]
    # a submodule's import runs its package's __init__ first
    assert {"app.runtime", "app.runtime.recording"} <= graph["app.export_mcap"]


def test_the_cycle_finder_reports_a_cycle_it_is_given():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": set()}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None


def test_no_import_chain_leads_a_module_back_to_itself():
    cycle = find_cycle(import_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_the_controller_imports_nothing_from_app_viser_or_threading():
    offending = []
    files = module_files()
    for name, path in files.items():
        if not name.startswith("controller"):
            continue
        for imported in imported_modules(path, name, files):
            top = imported.split(".")[0]
            if top in ("app", "viser", "threading"):
                offending.append(f"{name} imports {imported}")
    assert not offending, offending


def test_the_installed_packages_import_neither_playwright_nor_the_lab_folders():
    """The wheel holds app/ and controller/ only. Only the CLI reaches
    benchmarks/ and studies/, and refuses with what to run when they are
    absent (tests/test_cli.py); nothing imports playwright."""
    files = module_files()
    offending = []
    for name, path in files.items():
        if name.split(".")[0] not in ("app", "controller"):
            continue
        for imported in imported_modules(path, name, files):
            top = imported.split(".")[0]
            if top in ("playwright", "tests") or (top in ("benchmarks", "studies")
                                                  and name.split(".")[:2] != ["app", "cli"]):
                offending.append(f"{name} imports {imported}")
    assert not offending, offending


def test_no_gen3_constant_is_imported_outside_the_gen3_description():
    """``GEN3_*`` names live in ``controller.gen3`` (read from gen3.json); code
    that works for any arm reads the robot room instead. Tests (the Gen3's
    own) may import them."""
    offenders = []
    for package in (*PACKAGES, "examples"):
        for path in sorted((ROOT / package).rglob("*.py")):
            if path == ROOT / "controller" / "gen3.py":
                continue
            for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
                names = []
                if isinstance(node, ast.ImportFrom):
                    names = [alias.name for alias in node.names]
                elif isinstance(node, ast.Attribute):
                    names = [node.attr]
                elif isinstance(node, ast.Name):
                    names = [node.id]
                offenders += [f"{path.relative_to(ROOT)}: {n}" for n in names
                              if n.startswith("GEN3_")]
    assert not offenders, offenders
