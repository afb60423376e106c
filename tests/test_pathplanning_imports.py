"""island_aoa.pathplanning's structure: lazy names, no import circle, the moved names' old home."""

import ast
import json
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

import island_aoa.pathplanning as pathplanning

PACKAGE = Path(pathplanning.__file__).parent
HEAVY = ("multiprocess", "dill", "scipy.optimize", "island_aoa.backends", "island_aoa.optimize")


def _modules_after(code: str) -> set[str]:
    snippet = f"import json, sys\n{code}\nprint(json.dumps(sorted(sys.modules)))"
    out = subprocess.run(
        [sys.executable, "-c", snippet], capture_output=True, text=True, timeout=60, check=True
    )
    return set(json.loads(out.stdout))


@pytest.mark.parametrize("module", ["scene", "geometry", "exact", "certify", "cost"])
def test_importing_a_module_below_the_planner_loads_no_optimiser(module):
    loaded = _modules_after(f"import island_aoa.pathplanning.{module}")
    assert [m for m in HEAVY if m in loaded] == []
    assert "island_aoa.pathplanning.planner" not in loaded


def test_the_planner_loads_on_first_use():
    loaded = _modules_after("import island_aoa.pathplanning as p\nassert callable(p.plan)")
    assert "island_aoa.pathplanning.planner" in loaded and "island_aoa.backends" in loaded


def _imports(path: Path) -> set[str]:
    """The package modules a module imports at its top level (not under TYPE_CHECKING, not in functions)."""
    out = set()
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            if node.module:
                out.add(node.module.split(".")[0])
            else:
                out.update(alias.name for alias in node.names)
    return out


def test_the_modules_import_each_other_without_a_circle():
    graph = {p.stem: _imports(p) for p in PACKAGE.glob("*.py") if p.stem != "__init__"}
    state: dict[str, int] = {}

    def visit(name: str, trail: tuple[str, ...]) -> None:
        if state.get(name) == 2:
            return
        assert state.get(name) != 1, f"import circle: {' -> '.join((*trail, name))}"
        state[name] = 1
        for other in graph.get(name, ()):
            visit(other, (*trail, name))
        state[name] = 2

    for name in graph:
        visit(name, ())


def test_every_public_name_resolves_and_unknown_names_raise():
    for name in pathplanning.__all__:
        assert getattr(pathplanning, name) is not None
    with pytest.raises(AttributeError, match="no attribute 'nowhere'"):
        pathplanning.nowhere  # noqa: B018


@pytest.mark.parametrize(
    "name",
    [
        "NoPathError",
        "ShortestPath",
        "homotopy_paths",
        "narrow_passages",
        "shortest_path",
        "shortest_path_length",
    ],
)
def test_a_moved_name_asked_of_geometry_says_where_it_is_now(name):
    from island_aoa.pathplanning import exact, geometry

    # geometry imports nothing of exact (exact is built on it): its old names point the way
    with pytest.raises(
        AttributeError,
        match=rf"no attribute '{name}'; the exact solvers .* moved to island_aoa\.pathplanning\.exact",
    ):
        getattr(geometry, name)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert getattr(pathplanning, name) is getattr(exact, name)
