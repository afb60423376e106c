"""Checkpoints: save/load round trips, resuming after SIGKILL, refusing other runs' and malformed files."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
import zipfile

import numpy as np
import pytest

from island_aoa import METHODS, CheckpointError, IslandOptimizer, minimize
from island_aoa.backends import Backend, SerialBackend
from island_aoa.checkpoint import read_checkpoint

BOUNDS = [(-5.0, 5.0)] * 4


def sphere(x):
    return float(np.sum((x - 1.0) ** 2))


def same_result(a, b):
    np.testing.assert_array_equal(a.x, b.x)
    assert (a.fun, a.nfev, a.nit, a.status) == (b.fun, b.nfev, b.nit, b.status)
    np.testing.assert_array_equal(a.history, b.history)


@pytest.mark.parametrize("method", sorted(METHODS))
def test_save_load_round_trip_continues_the_same_run(method, tmp_path):
    kw = dict(method=method, maxiter=30, migration_interval=4, seed=3)
    expected = minimize(sphere, BOUNDS, **kw)
    path = tmp_path / "run.ckpt"
    with IslandOptimizer(sphere, BOUNDS, **kw) as opt:
        next(opt), next(opt), next(opt)  # 12 iterations, migrants pending
        opt.save(path)
    header, arrays = read_checkpoint(path)
    assert header["coordinator"]["nit"] == 12 and arrays["history"].shape == (12,)
    if method == "pso":
        assert {"extra.position", "extra.velocity"} <= set(arrays)
    with IslandOptimizer.load(path, sphere) as opt:
        assert opt.nit == 12
        same_result(expected, opt.run())


def test_ask_tell_state_saved_and_loaded_without_an_objective(tmp_path):
    expected = minimize(sphere, BOUNDS, maxiter=9, seed=1)
    opt = IslandOptimizer(None, BOUNDS, maxiter=9, seed=1)
    for _ in range(5):  # the initial population and four iterations
        X = opt.ask()
        opt.tell(X, [sphere(x) for x in X])
    opt.save(tmp_path / "a.npz")
    opt = IslandOptimizer.load(tmp_path / "a.npz")
    while not opt.done:
        X = opt.ask()
        opt.tell(X, [sphere(x) for x in X])
    same_result(expected, opt.result())


def test_minimize_checkpoint_resumes_and_a_finished_run_is_not_run_again(tmp_path):
    path = tmp_path / "run.ckpt"
    calls = []

    def sphere(x):  # the same name as the module's: a checkpoint checks the objective's name
        calls.append(1)
        return float(np.sum((x - 1.0) ** 2))

    first = minimize(sphere, BOUNDS, maxiter=17, seed=2, checkpoint=path)
    assert path.exists() and len(calls) == 40 * 18
    again = minimize(sphere, BOUNDS, maxiter=17, seed=2, checkpoint=path)
    same_result(first, again)
    assert len(calls) == 40 * 18  # nothing evaluated
    same_result(first, minimize(sphere, BOUNDS, maxiter=17, seed=2))


def test_checkpoint_with_stopping_rules(tmp_path):
    kw = dict(method="pso", maxiter=200, seed=4, f_target=1e-4)
    expected = minimize(sphere, BOUNDS, **kw)
    with IslandOptimizer(sphere, BOUNDS, checkpoint=tmp_path / "c", **kw) as opt:
        for _ in range(7):
            next(opt)
    resumed = minimize(sphere, BOUNDS, checkpoint=tmp_path / "c", **kw)
    same_result(expected, resumed)
    assert resumed.status == 4


RUNNER = textwrap.dedent(
    """
    import sys, time
    import numpy as np
    from island_aoa import minimize

    PAUSE = 0.002

    def slow_sphere(x):  # the test's slow_sphere, to the byte (its fingerprint is the same)
        time.sleep(PAUSE)
        return float(np.sum((x - 1.0) ** 2))

    minimize(slow_sphere, [(-5.0, 5.0)] * 4, method="pso", maxiter=60, migration_interval=3,
             seed=11, checkpoint=sys.argv[1])
    """
)


PAUSE = 0.0  # a global: the runner's pause is not part of the objective's fingerprint


def slow_sphere(x):  # the runner's slow_sphere, to the byte (its fingerprint is the same)
    time.sleep(PAUSE)
    return float(np.sum((x - 1.0) ** 2))


def test_resume_after_sigkill_equals_the_uninterrupted_run(tmp_path):
    path = tmp_path / "killed.ckpt"
    proc = subprocess.Popen([sys.executable, "-c", RUNNER, str(path)])
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:  # wait for a checkpoint a few epochs in
            if path.exists():
                try:
                    if read_checkpoint(path)[0]["coordinator"]["nit"] >= 9:
                        break
                except CheckpointError:
                    pass
            time.sleep(0.05)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    saved_nit = read_checkpoint(path)[0]["coordinator"]["nit"]
    assert 9 <= saved_nit < 60
    kw = dict(method="pso", maxiter=60, migration_interval=3, seed=11)
    resumed = minimize(slow_sphere, [(-5.0, 5.0)] * 4, checkpoint=path, **kw)
    same_result(minimize(slow_sphere, [(-5.0, 5.0)] * 4, **kw), resumed)


@pytest.mark.parametrize(
    ("change", "setting"),
    [
        (dict(seed=3), "seed"),
        (dict(pop_size=48), "pop_size"),
        (dict(method="aoa", islands=4), "method"),
        (dict(bounds=[(-4.0, 5.0)] * 4), "lower"),
        (dict(maxiter=21), "maxiter"),
        (dict(migration_interval=3), "migration_interval"),
        (dict(fun=lambda x: 0.0), "objective"),
        (dict(x0=[0.0] * 4), "initial population"),
        (dict(maxfev=500), "maxfev"),
    ],
)
def test_a_checkpoint_of_other_settings_is_refused(tmp_path, change, setting):
    path = tmp_path / "other.ckpt"
    minimize(sphere, BOUNDS, maxiter=20, seed=2, checkpoint=path)
    kw = dict(fun=sphere, bounds=BOUNDS, maxiter=20, seed=2, checkpoint=path)
    kw.update(change)
    with pytest.raises(CheckpointError, match=rf"{path}.*other settings: {setting}"):
        minimize(**kw)


def test_seed_none_resumes_the_saved_stream(tmp_path):
    path = tmp_path / "free.ckpt"
    with IslandOptimizer(sphere, BOUNDS, maxiter=20, checkpoint=path) as opt:
        next(opt)
        seed = opt.settings.seed_sequence()
    expected = minimize(sphere, BOUNDS, maxiter=20, seed=seed)
    same_result(expected, minimize(sphere, BOUNDS, maxiter=20, checkpoint=path))


def write_npz(path, **arrays):
    np.savez(path, **arrays)
    os.replace(str(path) + ".npz", path)


def header_array(obj):
    return np.frombuffer(json.dumps(obj).encode(), dtype=np.uint8)


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda p: p.write_bytes(b"not a checkpoint at all"), "is not a readable island_aoa checkpoint"),
        (lambda p: p.write_bytes(b""), "is not a readable"),
        (lambda p: write_npz(p, x=np.zeros(3)), "it has no header"),
        (lambda p: write_npz(p, header=np.frombuffer(b"{not json", dtype=np.uint8)), "not valid JSON"),
        (lambda p: write_npz(p, header=header_array({"format": "other"})), "is not an island_aoa checkpoint"),
        (lambda p: write_npz(p, header=np.array([object()], dtype=object)), "is not a readable"),
    ],
)
def test_a_malformed_checkpoint_is_an_error_naming_the_file(tmp_path, make, match):
    path = tmp_path / "bad.ckpt"
    make(path)
    with pytest.raises(CheckpointError, match=rf"{path}.*{match}|{match}.*") as info:
        minimize(sphere, BOUNDS, maxiter=5, seed=0, checkpoint=path)
    assert str(path) in str(info.value)


def tamper(path, edit_header=None, edit_arrays=None):
    header, arrays = read_checkpoint(path)
    if edit_header:
        edit_header(header)
    if edit_arrays:
        edit_arrays(arrays)
    with zipfile.ZipFile(path, "w") as archive:
        for name, value in {"header": header_array(header), **arrays}.items():
            with archive.open(name + ".npy", "w") as handle:
                np.lib.format.write_array(handle, value, allow_pickle=False)


@pytest.mark.parametrize(
    ("edit_header", "edit_arrays", "match"),
    [
        (lambda h: h["islands"]["rngs"][0].update(bit_generator="Evil"), None, "no known bit generator"),
        (lambda h: h["islands"]["rngs"][1]["state"].update(state="x"), None, "not a valid generator state"),
        (lambda h: h["coordinator"].update(nit=-1), None, "iteration count"),
        (lambda h: h["coordinator"].update(status=99), None, "status"),
        (None, lambda a: a.update(population=a["population"][:, :3]), "'population' should have shape"),
        (None, lambda a: a.update(nfev=a["nfev"] + 1), "evaluation counts"),
        (None, lambda a: a.update(history=a["history"][:-1]), "history"),
        (
            lambda h: h["islands"].update(extra=["velocity"]),
            None,
            r"strategy arrays \['velocity'\] that AOA does not declare",
        ),
    ],
)
def test_a_tampered_checkpoint_is_refused(tmp_path, edit_header, edit_arrays, match):
    path = tmp_path / "t.ckpt"
    with IslandOptimizer(sphere, BOUNDS, maxiter=20, seed=2, checkpoint=path) as opt:
        next(opt)
    tamper(path, edit_header, edit_arrays)
    with pytest.raises(CheckpointError, match=match) as info:
        minimize(sphere, BOUNDS, maxiter=20, seed=2, checkpoint=path)
    assert str(path) in str(info.value)


class NoSnapshots(SerialBackend):
    """An in-process backend that, like a third-party one, cannot hand out its islands."""

    snapshot = Backend.snapshot


def test_checkpoint_with_a_backend_that_cannot_snapshot_is_refused_before_the_run(tmp_path):
    calls = []

    def counted(x):
        calls.append(1)
        return sphere(x)

    with pytest.raises(NotImplementedError, match="NoSnapshots cannot yet"):
        minimize(counted, BOUNDS, maxiter=5, workers=NoSnapshots(), checkpoint=tmp_path / "p.ckpt")
    assert calls == [] and not (tmp_path / "p.ckpt").exists()


def test_a_checkpoint_of_islands_in_worker_processes_resumes_in_this_process(tmp_path):
    path = tmp_path / "w.ckpt"
    expected = minimize(sphere, BOUNDS, maxiter=30, seed=8)
    with IslandOptimizer(sphere, BOUNDS, maxiter=30, seed=8, workers=2, checkpoint=path) as opt:
        for _ in range(3):
            next(opt)
    same_result(expected, minimize(sphere, BOUNDS, maxiter=30, seed=8, checkpoint=path))


def test_load_refuses_another_objective(tmp_path):
    path = tmp_path / "n.ckpt"
    with IslandOptimizer(sphere, BOUNDS, maxiter=20, seed=2) as opt:
        next(opt)
        opt.save(path)

    def other(x):
        return 0.0

    with pytest.raises(CheckpointError, match="written for the objective 'sphere'; got 'other'"):
        IslandOptimizer.load(path, other)
    with pytest.raises(TypeError, match="load\\(\\) takes only options"):
        IslandOptimizer.load(path, sphere, seed=3)


def test_load_takes_back_an_objective_without_a_name_of_its_own(tmp_path):
    import functools

    def scaled(x, factor):
        return factor * float(np.sum(x**2))

    objective = functools.partial(scaled, factor=2.0)  # no __name__: it goes by its type's
    path = tmp_path / "p.ckpt"
    with IslandOptimizer(objective, BOUNDS, maxiter=20, seed=2) as opt:
        next(opt)
        opt.save(path)
        saved_at = opt.nit
    with IslandOptimizer.load(path, objective) as again:
        assert again.nit == saved_at > 0


def test_load_a_run_that_started_from_x0(tmp_path):
    kw = dict(maxiter=12, seed=5, x0=[1.0, 1.0, 1.0, 1.0])
    expected = minimize(sphere, BOUNDS, **kw)
    with IslandOptimizer(sphere, BOUNDS, **kw) as opt:
        next(opt)
        opt.save(tmp_path / "x0.ckpt")
    with IslandOptimizer.load(tmp_path / "x0.ckpt", sphere, checkpoint=tmp_path / "again.ckpt") as opt:
        same_result(expected, opt.run())
    # the copy keeps the digest of x0: the original call resumes from it, another x0 is refused
    same_result(expected, minimize(sphere, BOUNDS, checkpoint=tmp_path / "again.ckpt", **kw))
    with pytest.raises(CheckpointError, match="initial population"):
        minimize(sphere, BOUNDS, checkpoint=tmp_path / "again.ckpt", **{**kw, "x0": [0.0] * 4})
