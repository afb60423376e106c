"""One settings object: the public signatures, the checks and the checkpoint header all come from it."""

import dataclasses
import inspect

import pytest

from island_aoa import IslandOptimizer, minimize
from island_aoa.settings import RunSettings


def test_minimize_and_the_optimizer_take_exactly_the_settings():
    names = [f.name for f in dataclasses.fields(RunSettings)]
    for function in (minimize, IslandOptimizer):
        params = list(inspect.signature(function).parameters.values())
        assert [p.name for p in params[:2]] == ["fun", "bounds"]
        assert [p.name for p in params[2:]] == names
        assert all(p.kind is inspect.Parameter.KEYWORD_ONLY for p in params[2:])
        defaults = {f.name: f.default for f in dataclasses.fields(RunSettings)}
        assert {p.name: p.default for p in params[2:]} == defaults


def test_every_setting_is_documented_in_minimize():
    doc = minimize.__doc__
    for name in RunSettings.names():
        assert f"\n    {name} :" in doc or f", {name} :" in doc or f"\n    {name}, " in doc, name


def test_every_setting_says_how_a_checkpoint_treats_it():
    kinds = {f.name: f.metadata["checkpoint"] for f in dataclasses.fields(RunSettings)}
    assert set(kinds.values()) == {"match", "default", "free"}
    assert kinds["seed"] == kinds["maxiter"] == kinds["method"] == "match"
    assert kinds["workers"] == kinds["callback"] == kinds["maxtime"] == "free"


@pytest.mark.parametrize("caller", [minimize, IslandOptimizer])
def test_an_unknown_option_is_refused_with_the_nearest_names(caller):
    with pytest.raises(
        TypeError, match=r"got an unexpected keyword argument 'maxiters' \(did you mean 'maxiter'"
    ):
        caller(lambda x: 0.0, [(0, 1)], maxiters=3)


def test_settings_are_frozen_and_checked_once():
    s = RunSettings(maxiter=7, seed=3)
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.maxiter = 8
    assert s.replace(maxiter=9).maxiter == 9 and s.maxiter == 7
    with pytest.raises(ValueError, match="maxiter must be an integer >= 0"):
        s.replace(maxiter=-1)
    # the seed is taken once: spawning from the settings' copy leaves them as they were
    assert s.seed_sequence().spawn(2)[0].spawn_key == s.seed_sequence().spawn(2)[0].spawn_key
