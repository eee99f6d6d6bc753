"""Imports run one way: no cycle among the package's modules, and no layer imports one above it.

The graph is read from the source (the ast of every module), so it holds every import: at the
top of a module, inside a function, under ``TYPE_CHECKING``. Importing ``a.b.c`` counts as a
dependency on ``a.b.c`` alone; the package ``a.b`` that Python runs first is not counted, as
import linters do, or every package that re-exports its modules would be a cycle.
"""

from __future__ import annotations

import ast
from pathlib import Path

import racooper_sumo

PACKAGE = "racooper_sumo"
ROOT = Path(racooper_sumo.__file__).resolve().parent

BELOW_RL = ("perception", "phy", "demand", "mobility", "live")
"""Layers under rl (DESIGN.md, Layout): none of them imports rl."""


def module_files() -> dict[str, Path]:
    """Dotted module name -> source file, for every module of the package."""
    modules = {}
    for path in ROOT.rglob("*.py"):
        parts = (PACKAGE, *path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        modules[".".join(parts)] = path
    return modules


def imported_modules(module: str, path: Path, known: set[str]) -> set[str]:
    """The package's modules that ``module`` imports, anywhere in its source."""
    is_package = path.name == "__init__.py"
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = module.split(".")
                anchor = anchor[: len(anchor) - node.level + (1 if is_package else 0)]
                base = ".".join([*anchor, *([base] if base else [])])
            # ``from a import b`` imports the module a.b when there is one, else a name of a.
            names = [
                f"{base}.{a.name}" if f"{base}.{a.name}" in known else base for a in node.names
            ]
        else:
            continue
        found.update(name for name in names if name in known and name != module)
    return found


def import_graph() -> dict[str, set[str]]:
    files = module_files()
    known = set(files)
    return {module: imported_modules(module, path, known) for module, path in files.items()}


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle as the path [a, b, ..., a], or None when the graph has none."""
    done: set[str] = set()
    path: list[str] = []
    on_path: set[str] = set()

    def visit(node: str) -> list[str] | None:
        path.append(node)
        on_path.add(node)
        for target in sorted(graph.get(node, ())):
            if target in on_path:
                return [*path[path.index(target) :], target]
            if target not in done:
                cycle = visit(target)
                if cycle:
                    return cycle
        path.pop()
        on_path.discard(node)
        done.add(node)
        return None

    for start in sorted(graph):
        if start not in done:
            cycle = visit(start)
            if cycle:
                return cycle
    return None


def layer(module: str) -> str:
    """The top-level part of the package a module belongs to (``rl``, ``phy``, ``live``...)."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def room(module: str) -> str:
    """The part of the package a module is drawn in as one room: a sub-package (``rl``,
    ``perception``...) or a top-level module (``live``, ``city``...)."""
    return ".".join(module.split(".")[:2])


def crosses_rooms(module: str, target: str) -> bool:
    """Whether ``module``'s import of ``target`` is one between rooms. The package itself
    (``import racooper_sumo``, for ``__version__``) is no room: Python runs it before any of
    its modules, whoever names it."""
    return target != PACKAGE and room(target) != room(module)


def room_graph(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    """The import graph between rooms (`room`, `crosses_rooms`)."""
    rooms: dict[str, set[str]] = {}
    for module, targets in graph.items():
        rooms.setdefault(room(module), set()).update(
            room(t) for t in targets if crosses_rooms(module, t)
        )
    return rooms


def test_the_graph_sees_the_imports_it_must_hold():
    """The walk finds imports at the top, in functions and of sibling modules."""
    graph = import_graph()
    assert f"{PACKAGE}.rl.ppo" in graph[f"{PACKAGE}.rl.hppo"]
    assert f"{PACKAGE}.rl.agent" in graph[f"{PACKAGE}.rl.ppo"]
    assert f"{PACKAGE}.rl.evaluate" in graph[f"{PACKAGE}.cli.run"]  # inside a function


def test_find_cycle_reports_a_cycle_it_is_given():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert find_cycle(graph) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set(), "c": {"a", "b"}}) is None


def test_no_import_cycle_among_the_package_modules():
    cycle = find_cycle(import_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle or [])


def reaches(graph: dict[str, set[str]], start: str) -> set[str]:
    """The nodes ``start`` leads to through one or more edges of ``graph``."""
    seen: set[str] = set()
    todo = list(graph.get(start, ()))
    while todo:
        node = todo.pop()
        if node not in seen:
            seen.add(node)
            todo.extend(graph.get(node, ()))
    return seen


def test_no_room_imports_one_above_it():
    """With every sub-package taken as one room, the rooms still import one way: no module
    imports one of a room that imports its own room back (as `perception.recording` once
    imported `live`, which imports perception). Every such import is listed."""
    graph = import_graph()
    rooms = room_graph(graph)
    back = sorted(
        f"{module} -> {target}"
        for module, targets in graph.items()
        for target in targets
        if crosses_rooms(module, target) and room(module) in reaches(rooms, room(target))
    )
    assert not back, "imports between rooms that import each other: " + "; ".join(back)


def test_no_layer_below_rl_imports_rl():
    upward = sorted(
        f"{module} imports {target}"
        for module, targets in import_graph().items()
        if layer(module) in BELOW_RL
        for target in targets
        if layer(target) == "rl"
    )
    assert not upward, "; ".join(upward)


def test_only_the_command_line_imports_the_command_line():
    from_library = sorted(
        f"{module} imports {target}"
        for module, targets in import_graph().items()
        if layer(module) != "cli"
        for target in targets
        if layer(target) == "cli"
    )
    assert not from_library, "; ".join(from_library)
