"""The kernel's files import each other without cycles.

Every import of an `mcaframe.*` module counts, at module level and inside functions alike: a
deferred import only hides a cycle from the interpreter, not from a reader. Imports under
`if TYPE_CHECKING:` are left out, since they never run and exist only for annotations.
"""

from __future__ import annotations

import ast
from pathlib import Path

import mcaframe

KERNEL = Path(mcaframe.__file__).parent


def _module_name(path: Path) -> str:
    parts = ("mcaframe",) + path.relative_to(KERNEL).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _imports(tree: ast.AST, name: str, is_package: bool, known: set[str]) -> set[str]:
    """The kernel modules `name` imports (a `from pkg import sub` names the submodule)."""
    found: set[str] = set()
    package = name if is_package else name.rpartition(".")[0]

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")
                anchor = anchor[:len(anchor) - (node.level - 1)]
                base = ".".join(anchor + ([base] if base else []))
            found.add(base)
            found.update(f"{base}.{alias.name}" for alias in node.names)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return {imported for imported in found if imported in known and imported != name}


def kernel_imports() -> dict[str, set[str]]:
    files = {_module_name(p): p for p in KERNEL.rglob("*.py")}
    known = set(files)
    return {name: _imports(ast.parse(path.read_text(), str(path)), name,
                           path.name == "__init__.py", known)
            for name, path in files.items()}


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle as [a, b, ..., a], or None (iterative depth-first search)."""
    state: dict[str, int] = {}  # 1 on the current path, 2 done
    for start in sorted(graph):
        if state.get(start):
            continue
        path = [start]
        stack = [iter(sorted(graph[start]))]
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
                stack.append(iter(sorted(graph.get(nxt, ()))))
    return None


def _without_packages(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    """A package's __init__ re-exporting its own submodules is no cycle a reader trips on:
    drop edges from a package to the modules inside it."""
    return {name: {t for t in targets if not t.startswith(name + ".")}
            for name, targets in graph.items()}


def test_the_cycle_finder_finds_a_cycle_and_accepts_a_tree():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b", "c"}, "b": {"c"}, "c": set()}) is None


def test_the_walk_sees_deferred_and_relative_imports():
    tree = ast.parse("def f():\n    from mcaframe.plan import Plan\nfrom . import copies\n"
                     "if TYPE_CHECKING:\n    import mcaframe.batch\n")
    known = {"mcaframe.plan", "mcaframe.copies", "mcaframe.batch", "mcaframe.x"}
    assert _imports(tree, "mcaframe.x", False, known) == {"mcaframe.plan", "mcaframe.copies"}


def test_no_import_cycle_among_the_kernel_files():
    graph = _without_packages(kernel_imports())
    assert "mcaframe.partition" in graph["mcaframe.plan"]  # the walk does see imports
    cycle = find_cycle(graph)
    assert cycle is None, "import cycle in mcaframe/: " + " -> ".join(cycle)
