"""A checkpoint is trusted only after it is checked: whose objective it is, that it was not edited, that its values can be a run's."""

import json
import threading
import warnings

import numpy as np
import pytest

from island_aoa import CheckpointError, IslandOptimizer, minimize
from island_aoa.checkpoint import read_checkpoint, state_checksum, write_checkpoint

BOUNDS = [(-5.0, 5.0)] * 3


def sphere(x):
    return float(np.sum(x**2))


def test_two_lambdas_of_one_name_do_not_share_a_checkpoint(tmp_path):
    path = tmp_path / "run.ckpt"
    first = minimize(lambda x: float(np.sum(x**2)), BOUNDS, maxiter=10, seed=0, checkpoint=path)
    with pytest.raises(CheckpointError, match="objective fingerprint"):
        minimize(lambda x: -float(np.sum(x**2)), BOUNDS, maxiter=10, seed=0, checkpoint=path)
    again = minimize(lambda x: float(np.sum(x**2)), BOUNDS, maxiter=10, seed=0, checkpoint=path)
    assert (again.fun, again.nfev) == (first.fun, first.nfev)


def test_closure_values_are_part_of_the_objective_but_a_call_counter_is_not(tmp_path):
    def shifted(centre, counter):
        def f(x):
            counter.append(1)
            return float(np.sum((x - centre) ** 2))

        return f

    path = tmp_path / "c.ckpt"
    calls = []
    minimize(shifted(1.0, calls), BOUNDS, maxiter=10, seed=0, checkpoint=path)
    assert len(calls) == 440
    minimize(
        shifted(1.0, calls), BOUNDS, maxiter=10, seed=0, checkpoint=path
    )  # the counter grew: same objective
    assert len(calls) == 440  # a finished run: nothing evaluated
    with pytest.raises(CheckpointError, match="objective fingerprint"):
        minimize(shifted(2.0, calls), BOUNDS, maxiter=10, seed=0, checkpoint=path)
    with pytest.raises(CheckpointError, match="objective is 'f' there and 'sphere' here"):
        minimize(sphere, BOUNDS, maxiter=10, seed=0, checkpoint=path)


def test_args_are_part_of_the_objective(tmp_path):
    def f(x, c):
        return float(np.sum((x - c) ** 2))

    path = tmp_path / "a.ckpt"
    minimize(f, BOUNDS, args=(1.0,), maxiter=5, seed=0, checkpoint=path)
    with pytest.raises(CheckpointError, match="objective fingerprint"):
        minimize(f, BOUNDS, args=(2.0,), maxiter=5, seed=0, checkpoint=path)


def test_an_objective_that_cannot_be_fingerprinted_is_named_by_checkpoint_key(tmp_path):
    lock = threading.Lock()

    def locked(x, lock=lock):
        with lock:
            return float(np.sum(x**2))

    path = tmp_path / "k.ckpt"
    with pytest.warns(UserWarning, match="cannot be fingerprinted .* pass checkpoint_key"):
        minimize(locked, BOUNDS, maxiter=5, seed=0, checkpoint=path)
    keyed = tmp_path / "keyed.ckpt"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        minimize(locked, BOUNDS, maxiter=5, seed=0, checkpoint=keyed, checkpoint_key="locked sphere v1")
        minimize(locked, BOUNDS, maxiter=5, seed=0, checkpoint=keyed, checkpoint_key="locked sphere v1")
    with pytest.raises(CheckpointError, match="checkpoint_key"):
        minimize(locked, BOUNDS, maxiter=5, seed=0, checkpoint=keyed, checkpoint_key="locked sphere v2")


def rewrite(path, change, recompute=True):
    """Load the checkpoint, apply ``change(header, arrays)``, write it back (with a fresh checksum or the old one)."""
    header, arrays = read_checkpoint(path)
    change(header, arrays)
    header.pop("format"), header.pop("version")
    if recompute:
        header["checksum"] = state_checksum(header, arrays)
    write_checkpoint(path, header, arrays)


def set_array(name, fn):
    def change(header, arrays):
        value = arrays[name].copy()
        fn(value)
        arrays[name] = value

    return change


EDITS = {
    "population NaN": (
        set_array("population", lambda a: a.__setitem__((0, 0, 0), np.nan)),
        "population holds",
    ),
    "population outside": (
        set_array("population", lambda a: a.__setitem__((0, 1, 1), 1e6)),
        "outside the bounds",
    ),
    "fitness NaN": (set_array("fitness", lambda a: a.fill(np.nan)), "fitness holds NaN"),
    "best worse than a member": (
        set_array("best_ever_f", lambda a: a.__iadd__(1.0)),
        "best ever value is worse",
    ),
    "negative nfev": (set_array("nfev", lambda a: a.__setitem__(0, -5)), "evaluation count"),
    "NaN history": (set_array("history", lambda a: a.__setitem__(2, np.nan)), "history"),
    "rising history": (set_array("history", lambda a: a.__setitem__(-1, a[0] + 1.0)), "history"),
}


@pytest.mark.parametrize("edit", sorted(EDITS))
def test_values_no_run_could_hold_are_refused_even_with_a_valid_checksum(tmp_path, edit):
    path = tmp_path / "edited.ckpt"
    with IslandOptimizer(sphere, BOUNDS, maxiter=30, seed=1, checkpoint=path) as opt:
        for _ in range(3):
            next(opt)
    change, match = EDITS[edit]
    rewrite(path, change)
    with pytest.raises(CheckpointError, match=match):
        minimize(sphere, BOUNDS, maxiter=30, seed=1, checkpoint=path)
    with pytest.raises(CheckpointError, match=match):
        IslandOptimizer.load(path, sphere)


def test_an_edit_that_keeps_every_invariant_is_caught_by_the_checksum(tmp_path):
    path = tmp_path / "moved.ckpt"
    with IslandOptimizer(sphere, BOUNDS, maxiter=30, seed=1, checkpoint=path) as opt:
        for _ in range(3):
            next(opt)
    rewrite(path, set_array("best_ever_x", lambda a: a.__imul__(0.5)), recompute=False)
    with pytest.raises(CheckpointError, match="changed after it was written"):
        minimize(sphere, BOUNDS, maxiter=30, seed=1, checkpoint=path)


def test_a_finished_checkpoint_is_returned_without_being_written_again(tmp_path):
    path = tmp_path / "done.ckpt"
    first = minimize(sphere, BOUNDS, maxiter=10, seed=0, checkpoint=path)
    before = path.stat()
    again = minimize(sphere, BOUNDS, maxiter=10, seed=0, checkpoint=path)
    after = path.stat()
    assert (after.st_ino, after.st_mtime_ns) == (before.st_ino, before.st_mtime_ns)
    assert (again.fun, again.nfev, again.status) == (first.fun, first.nfev, first.status)
    np.testing.assert_array_equal(again.population, first.population)
    header = json.loads(bytes(np.load(path)["header"]).decode())
    assert header["version"] == 2 and len(header["checksum"]) == 64


def test_a_second_run_on_a_checkpoint_path_in_use_is_refused_at_once(tmp_path):
    from island_aoa.checkpoint import CheckpointLockedError

    path = tmp_path / "busy.ckpt"
    with IslandOptimizer(sphere, BOUNDS, maxiter=10, seed=0, checkpoint=path) as opt:
        next(opt)
        with pytest.raises(CheckpointLockedError, match=r"busy\.ckpt"):
            minimize(sphere, BOUNDS, maxiter=10, seed=0, checkpoint=path)
        with pytest.raises(CheckpointLockedError):
            IslandOptimizer.load(path, sphere, checkpoint=path)
    assert minimize(sphere, BOUNDS, maxiter=10, seed=0, checkpoint=path).nit == 10  # released by close()
    assert not (tmp_path / "busy.ckpt.lock").exists()
