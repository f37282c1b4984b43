"""The package layering holds and no module imports itself through others.

Floors, from the ground up: ``adaptctl.analysis``; ``adaptctl.blocks``; ``adaptctl.plants`` and
``adaptctl.mrac``; then the application inside ``adaptctl``: its value types and plant files
(``adaptctl.argtypes``, ``adaptctl.plantfile``), the scenarios, the report, the subcommands and
the command line.  A module may import from its own floor or below, never above; and the graph of
imports between the library's modules (every import statement, at module level or in a function,
and every compiled kernel a module attaches by name) has no cycle.  ``from package import name``
counts as an import of the submodule ``package.name`` when that is a module, else of the package
itself; a package's submodules do not count as importing their own package's ``__init__``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: Installed package -> its folder in the repository (pyproject's ``package-dir``).
FOLDERS = {"adaptctl.analysis": "analysis", "adaptctl.blocks": "blocks",
           "adaptctl.plants": "plants", "adaptctl.mrac": "mrac", "adaptctl": "adaptctl"}
#: The floors, most specific prefix first wins (see :func:`floor`).
FLOORS = {"adaptctl.analysis": 0, "adaptctl.blocks": 1, "adaptctl.plants": 2, "adaptctl.mrac": 2,
          "adaptctl": 3, "adaptctl.argtypes": 3, "adaptctl.plantfile": 3,
          "adaptctl.scenarios": 4, "adaptctl.report": 5, "adaptctl.commands": 6,
          "adaptctl.cli": 7}


def module_files() -> dict[str, Path]:
    """Every module of the library packages, by installed dotted name."""
    found = {}
    for package, folder in FOLDERS.items():
        for path in sorted((ROOT / folder).rglob("*.py")):
            parts = list(path.relative_to(ROOT / folder).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            name = ".".join([package, *parts])
            if package == "adaptctl" and parts and f"adaptctl.{parts[0]}" in FOLDERS:
                continue
            found[name] = path
    return found


MODULES = module_files()


def imports_of(name: str, path: Path) -> set[str]:
    """Library modules imported by module ``name`` (absolute and relative imports)."""
    is_package = path.name == "__init__.py"
    package = name if is_package else name.rpartition(".")[0]
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            targets = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in MODULES else base
                       for alias in node.names]
        elif isinstance(node, ast.Constant) and node.value in MODULES:
            targets = [node.value]          # a module loaded by name (a lazily compiled kernel)
        else:
            continue
        for target in targets:
            while target and target not in MODULES:        # `import a.b.c` of a name inside
                target = target.rpartition(".")[0]
            if target and target != name and not name.startswith(target + "."):
                out.add(target)
    return out


GRAPH = {name: imports_of(name, path) for name, path in MODULES.items()}


def floor(name: str) -> int:
    """The floor of a module: that of the longest prefix of its name in :data:`FLOORS`."""
    parts = name.split(".")
    for k in range(len(parts), 0, -1):
        if ".".join(parts[:k]) in FLOORS:
            return FLOORS[".".join(parts[:k])]
    raise KeyError(name)


@pytest.mark.parametrize("name", sorted(MODULES))
def test_no_import_from_a_higher_floor(name):
    upward = sorted(t for t in GRAPH[name] if floor(t) > floor(name))
    assert upward == [], f"{name} (floor {floor(name)}) imports {upward}"


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle of ``graph`` as a closed path, or ``None``."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(v: str) -> list[str] | None:
        state[v] = 1
        stack.append(v)
        for w in sorted(graph.get(v, ())):
            if state.get(w) == 1:
                return stack[stack.index(w):] + [w]
            if w not in state and (cycle := visit(w)):
                return cycle
        stack.pop()
        state[v] = 2
        return None

    for v in sorted(graph):
        if v not in state and (cycle := visit(v)):
            return cycle
    return None


def test_no_import_cycle():
    assert find_cycle(GRAPH) is None, " -> ".join(find_cycle(GRAPH))


def test_checks_can_fail():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None
    assert "adaptctl.analysis.interactor" in GRAPH["adaptctl.mrac.matching"]
    assert "adaptctl.mrac.kernels" in GRAPH["adaptctl.mrac.output_tracking"]   # a kernel tie
    assert (floor("adaptctl.cli") > floor("adaptctl.mrac.matching")
            > floor("adaptctl.analysis.interactor"))


INITS = sorted(name for name, path in MODULES.items() if path.name == "__init__.py")


@pytest.mark.parametrize("name", INITS)
def test_package_init_has_one_import_block_and_one_all(name):
    body = ast.parse(MODULES[name].read_text()).body
    kinds = ["doc" if isinstance(n, ast.Expr) and isinstance(n.value, ast.Constant) and i == 0
             else "import" if isinstance(n, ast.Import | ast.ImportFrom) else "other"
             for i, n in enumerate(body)]
    imports = [i for i, k in enumerate(kinds) if k == "import"]
    if imports:
        assert imports == list(range(imports[0], imports[-1] + 1)), f"{name}: imports split"
    assigns = [n for n in body if isinstance(n, ast.Assign | ast.AnnAssign | ast.AugAssign)
               and any(ast.unparse(t) == "__all__"
                       for t in (n.targets if isinstance(n, ast.Assign) else [n.target]))]
    assert len(assigns) == (1 if imports else len(assigns)) and len(assigns) <= 1, (
        f"{name}: {len(assigns)} __all__ statements")


def test_no_reference_to_documents_outside_the_repository():
    outside = ("SPEC §", "SPEC.md", "DEVELOPERS.md")
    offenders = [name for name, path in MODULES.items()
                 if any(word in path.read_text() for word in outside)]
    assert offenders == []
