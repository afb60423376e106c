"""``import island_aoa`` stays light: heavy modules load on first use of a name that needs them."""

import json
import subprocess
import sys

import pytest

HEAVY = (
    "multiprocess",
    "dill",
    "dask",
    "distributed",
    "cloudpickle",
    "scipy.optimize",
    "scipy.special",
    "scipy.stats",
    "matplotlib",
    "island_aoa.backends",
    "island_aoa.optimize",
    "island_aoa.pathplanning",
)


def _modules_after(code):
    snippet = f"import json, sys\n{code}\nprint(json.dumps(sorted(sys.modules)))"
    out = subprocess.run(
        [sys.executable, "-c", snippet], capture_output=True, text=True, timeout=60, check=True
    )
    return set(json.loads(out.stdout))


def test_import_island_aoa_loads_none_of_the_heavy_modules():
    loaded = _modules_after("import island_aoa")
    assert "island_aoa.strategies" in loaded and "numpy" in loaded
    assert [m for m in HEAVY if m in loaded] == []


def test_the_lazy_names_load_on_first_use_and_are_the_real_objects():
    loaded = _modules_after(
        "import island_aoa\n"
        "from island_aoa.optimize import minimize\n"
        "assert island_aoa.minimize is minimize\n"
        "from island_aoa.backends import IslandPool\n"
        "assert island_aoa.IslandPool is IslandPool\n"
        "assert island_aoa.DEFAULT_MIGRATION_INTERVAL == 5"
    )
    assert {"island_aoa.optimize", "island_aoa.backends", "multiprocess"} <= loaded


def test_subpackage_attribute_loads_it():
    loaded = _modules_after("import island_aoa\nassert island_aoa.pathplanning.SCENES")
    assert "island_aoa.pathplanning" in loaded


def test_every_public_name_resolves_and_unknown_names_raise():
    import island_aoa

    for name in island_aoa.__all__:
        assert getattr(island_aoa, name) is not None
    assert set(island_aoa.__all__) <= set(dir(island_aoa))
    with pytest.raises(AttributeError, match="no attribute 'not_a_name'"):
        island_aoa.not_a_name  # noqa: B018


def test_strategies_have_one_home_and_the_old_names_still_work():
    import island_aoa
    from island_aoa import baselines, island, strategies

    # island.AOA, the name from before strategies/ existed, is gone: island.py imports no strategy
    assert not hasattr(island, "AOA") and strategies.AOA is island_aoa.AOA
    assert (baselines.PSO, baselines.GA, baselines.ACOR) == (strategies.PSO, strategies.GA, strategies.ACOR)
    for method in island_aoa.METHODS.values():
        assert type(method.strategy).__module__.startswith("island_aoa.strategies.")
        assert isinstance(method.strategy, island.Strategy)
