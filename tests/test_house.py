"""The package's structure: no import circle, no long function, every module in docs/layout.md, whole __all__s."""

import ast
import importlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "island_aoa"
MAX_FUNCTION_LINES = 100


def modules():
    """Every module of the package: dotted name -> file."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def imported(name, path, known):
    """The package modules that ``name`` imports anywhere in its file (functions and TYPE_CHECKING too)."""
    is_package = path.name == "__init__.py"
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = name.split(".")
            base = base[: len(base) - node.level + is_package] if node.level else []
            module = ".".join(base + ([node.module] if node.module else []))
            targets = [f"{module}.{a.name}" if f"{module}.{a.name}" in known else module for a in node.names]
        else:
            continue
        for target in targets:
            while target and target not in known and "." in target:
                target = target.rsplit(".", 1)[0]
            if target in known and target != name:
                found.add(target)
    return found


def test_no_import_circle_in_the_package():
    known = modules()
    # a package's __init__ is imported before any of its modules: edges into a package are left out
    graph = {
        m: {d for d in imported(m, p, known) if known[d].name != "__init__.py"} for m, p in known.items()
    }
    state, circles = {}, []

    def visit(m, stack):
        state[m] = "open"
        for d in sorted(graph[m]):
            if state.get(d) == "open":
                circles.append([*stack[stack.index(d) :], d])
            elif d not in state:
                visit(d, [*stack, d])
        state[m] = "done"

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])
    assert circles == []


def function_lengths():
    for path in sorted(PACKAGE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                lines = node.end_lineno - node.lineno + 1
                first = node.body[0]
                if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
                    lines -= first.end_lineno - first.lineno + 1  # the docstring
                yield f"{path.relative_to(ROOT)}:{node.lineno} {node.name}", lines


def test_no_function_over_a_hundred_lines():
    assert [(where, n) for where, n in function_lengths() if n > MAX_FUNCTION_LINES] == []


def test_docs_layout_names_every_module_and_no_other():
    page = (ROOT / "docs" / "layout.md").read_text()
    listed = set(re.findall(r"^\| `(island_aoa/[\w/]+\.py)` \|", page, flags=re.M))
    files = {str(p.relative_to(ROOT)) for p in PACKAGE.rglob("*.py")}
    assert sorted(files - listed) == [] and sorted(listed - files) == []


def test_no_module_imports_from_a_layer_below_its_own():
    page = (ROOT / "docs" / "layout.md").read_text()
    layer = {
        path[:-3].replace("/__init__", "").replace("/", "."): int(n)
        for path, n in re.findall(r"^\| `(island_aoa/[\w/]+\.py)` \| (\d) ", page, flags=re.M)
    }
    known = modules()
    wrong = [
        (m, d)
        for m, path in known.items()
        for d in imported(m, path, known)
        if m in layer and d in layer and layer[d] > layer[m]
    ]
    assert wrong == []


@pytest.mark.parametrize("name", sorted(modules()))
def test_every_name_in_all_exists(name):
    module = importlib.import_module(name)
    names = getattr(module, "__all__", [])
    assert len(names) == len(set(names))
    assert [n for n in names if not hasattr(module, n)] == []


def test_the_top_level_exports_every_strategy_and_the_backend_interface():
    import island_aoa
    from island_aoa import strategies

    for name in (*strategies.__all__, "Backend", "IslandPool", "RunSettings", "MigrationPolicy"):
        assert name in island_aoa.__all__, name
