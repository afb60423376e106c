"""The mealpy bridge: job checks, the job/result file round trip, the runner's logic.

Everything here runs in-process against a stub of mealpy, or against a fake
environment whose "python" fails or hangs on purpose; no virtual environment
is built.  The tests at the end use a real mealpy environment only when
``ISLAND_AOA_MEALPY_ENV`` names one made by ``ensure_mealpy_env``.
"""

from __future__ import annotations

import importlib.util
import itertools
import json
import os
import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pytest

from reproduction import _mealpy_runner as runner
from reproduction import mealpy_bridge as bridge
from reproduction.mealpy_bridge import (
    ENV_REQUIREMENTS,
    MARKER_FORMAT,
    MARKER_NAME,
    MEALPY_ALGORITHMS,
    PAPER_PEERS,
    ensure_mealpy_env,
    read_env_marker,
    resolve_algorithm,
    run_mealpy,
    validate_job,
)

JOB = {"algorithm": "AOA", "function": "F1", "dim": 5, "pop_size": 10, "epochs": 7, "seed": 3}


# ----------------------------------------------------------------- stand-ins


class Sphere:
    """A stand-in for ``island_aoa.benchmarks`` F1: sum of squares on [-100, 100]^d."""

    noisy = False

    def __init__(self, dim: int):
        self.dim = dim
        self.bounds = (np.full(dim, -100.0), np.full(dim, 100.0))

    def evaluate(self, X):
        return np.sum(X**2, axis=1)


class NoisySphere(Sphere):
    noisy = True

    def evaluate(self, X, rng):
        return np.sum(X**2, axis=1) + rng.random(X.shape[0])


class ShiftedSphere(Sphere):
    def __init__(self, dim, shift):
        super().__init__(dim)
        self.shift = np.asarray(shift, float)

    def evaluate(self, X):
        return np.sum((X - self.shift) ** 2, axis=1)


def get_stand_in(name, dim, shift=None):
    if name == "F1":
        return Sphere(dim or 30) if shift is None else ShiftedSphere(dim or 30, shift)
    if name == "F7":
        return NoisySphere(dim or 30)
    raise KeyError(f"no benchmark {name!r}")


class StubFloatVar:
    def __init__(self, lb, ub, name="float"):
        self.lb, self.ub, self.name = np.array(lb, float), np.array(ub, float), name


class StubOptimizer:
    """Random search shaped like a mealpy optimiser: pop_size evaluations at the
    start and pop_size more each epoch, seeded only by ``solve(seed=...)``."""

    last = None  # the most recent instance, so a test can look at what it was given

    def __init__(self, epoch, pop_size, **params):
        self.epoch, self.pop_size, self.params = epoch, pop_size, params
        self.nfe_counter = 1  # mealpy starts its own count at 1
        type(self).last = self

    def get_parameters(self):
        return {"epoch": self.epoch, "pop_size": self.pop_size, **self.params}

    def solve(self, problem, seed=None):
        self.problem, self.seed = problem, seed
        rng = np.random.default_rng(seed)
        lb, ub, f = problem["bounds"].lb, problem["bounds"].ub, problem["obj_func"]
        best_x, best_f = None, np.inf
        self.history = types.SimpleNamespace(list_global_best_fit=[])
        for generation in range(self.epoch + 1):
            for x in rng.uniform(lb, ub, (self.pop_size, lb.size)):
                fx = f(x)
                self.nfe_counter += 1
                if fx < best_f:
                    best_x, best_f = x, fx
            if generation:
                self.history.list_global_best_fit.append(best_f)
        return types.SimpleNamespace(solution=best_x, target=types.SimpleNamespace(fitness=best_f))


def stub_mealpy():
    """``import_module`` for the runner, serving stub modules for mealpy and every entry."""
    modules = {"mealpy": types.SimpleNamespace(FloatVar=StubFloatVar, __version__="0.0-stub")}
    for algorithm in MEALPY_ALGORITHMS.values():
        module = modules.setdefault(algorithm.module, types.SimpleNamespace())
        setattr(module, algorithm.class_name, StubOptimizer)

    def import_module(name):
        try:
            return modules[name]
        except KeyError:
            raise ModuleNotFoundError(f"No module named {name!r} (stub)") from None

    return import_module


def run_stub(job):
    return runner.run_job(job, import_module=stub_mealpy(), get_benchmark=get_stand_in)


def fake_env(tmp_path: Path, script: str) -> Path:
    """A directory that passes for a finished environment, its python a shell script."""
    if os.name == "nt":
        pytest.skip("the fake environment's interpreter is a POSIX shell script")
    env = tmp_path / "env"
    (env / "bin").mkdir(parents=True)
    python = env / "bin" / "python"
    python.write_text("#!/bin/sh\n" + script + "\n")
    python.chmod(0o755)
    (env / "pyvenv.cfg").write_text("home = /nowhere\n")
    marker = {"format": MARKER_FORMAT, "requirements": list(ENV_REQUIREMENTS)}
    (env / MARKER_NAME).write_text(json.dumps(marker))
    return env


# ---------------------------------------------------------------------- jobs


def test_validate_job_fills_defaults_and_resolves_class_names():
    job = validate_job({**JOB, "algorithm": "OriginalAOA", "dim": None})
    assert job == {**JOB, "dim": None, "params": {}, "shift": None}
    assert validate_job({k: v for k, v in JOB.items() if k != "dim"})["dim"] is None


@pytest.mark.parametrize(
    "change, message",
    [
        ({"seed": None}, "seed"),
        ({"seed": True}, "seed"),
        ({"pop_size": 0}, "pop_size"),
        ({"epochs": 2.5}, "epochs"),
        ({"epoch": 500}, "unknown keys \\['epoch'\\]"),
        ({"algorithm": "SSAX"}, "unknown mealpy algorithm"),
        ({"function": ""}, "function"),
        ({"params": {"epoch": 3}}, "may not set 'epoch'"),
        ({"params": {"miu": object()}}, "JSON"),
        ({"shift": 3.0}, "shift"),
        ({"shift": []}, "shift"),
        ({"shift": [0.0, float("nan"), 0, 0, 0]}, "finite"),
        ({"shift": [0.0, True, 0, 0, 0]}, "shift"),
        ({"shift": [0.0, 1.0]}, "'shift' has 2 numbers; 'dim' is 5"),
    ],
)
def test_validate_job_rejects(change, message):
    with pytest.raises(ValueError, match=message):
        validate_job({**JOB, **change})


def test_validate_job_names_missing_keys():
    with pytest.raises(ValueError, match=r"missing keys \['seed'\]"):
        validate_job({k: v for k, v in JOB.items() if k != "seed"})


def test_registry_paths_and_peers():
    assert resolve_algorithm("AOA")[1].path == "mealpy.math_based.AOA.OriginalAOA"
    assert resolve_algorithm("SSA")[1].path == "mealpy.swarm_based.SSO.OriginalSSO"  # salp, not sparrow
    assert resolve_algorithm("DA")[1].path == "mealpy.swarm_based.DO.OriginalDO"
    assert all(a.path.startswith("mealpy.") for a in MEALPY_ALGORITHMS.values())
    assert set(PAPER_PEERS.values()) <= set(MEALPY_ALGORITHMS)
    assert dict(MEALPY_ALGORITHMS["AOA"].params) == {"alpha": 5, "miu": 0.5, "moa_min": 0.2, "moa_max": 0.9}
    with pytest.raises(TypeError):
        MEALPY_ALGORITHMS["AOA"].params["miu"] = 0.499  # shared defaults stay put


# -------------------------------------------------------------------- runner


def test_counting_objective_counts_and_threads_noise():
    f = runner.CountingObjective(Sphere(2))
    assert [f(np.array([3.0, 4.0])), f(np.array([1.0, 0.0]))] == [25.0, 1.0]
    assert (f.nfev, f.min_value) == (2, 1.0)
    g = runner.CountingObjective(NoisySphere(2), np.random.default_rng(5))
    h = runner.CountingObjective(NoisySphere(2), np.random.default_rng(5))
    x = np.zeros(2)
    assert [g(x), g(x)] == [h(x), h(x)] and g(x) != g(x)
    with pytest.raises(ValueError, match="noise generator"):
        runner.CountingObjective(NoisySphere(2))


def test_run_job_result_fields_and_counts():
    result = run_stub({**JOB, "params": {"miu": 0.499}})
    model = StubOptimizer.last
    assert result["job"] == {**JOB, "params": {"miu": 0.499}, "shift": None}
    assert result["algorithm_class"] == "mealpy.math_based.AOA.OriginalAOA"
    assert result["params"] == {"alpha": 5, "miu": 0.499, "moa_min": 0.2, "moa_max": 0.9}
    assert result["mealpy_parameters"] == {"epoch": 7, "pop_size": 10, **result["params"]}
    assert result["nfev"] == 10 * (7 + 1)  # the wrapper's count, not mealpy's
    assert result["mealpy_nfe"] == result["nfev"] + 1
    assert len(result["history"]) == 7
    assert all(a >= b for a, b in itertools.pairwise(result["history"]))
    assert result["best_fitness"] == result["history"][-1] == result["min_evaluated"]
    assert result["best_fitness"] == pytest.approx(float(np.sum(np.square(result["best_position"]))))
    assert len(result["best_position"]) == 5
    assert result["solve_time"] > 0
    assert result["versions"]["mealpy"] == "0.0-stub"
    assert result["versions"]["numpy"] == np.__version__
    assert model.seed == 3 and model.problem["log_to"] is None and model.problem["minmax"] == "min"
    assert list(model.problem["bounds"].lb) == [-100.0] * 5
    json.dumps(result, allow_nan=False)  # plain Python, nothing numpy


def test_run_job_seed_decides_everything():
    a, b, c = run_stub(JOB), run_stub(JOB), run_stub({**JOB, "seed": 4})
    assert a["best_position"] == b["best_position"] and a["history"] == b["history"]
    assert a["best_position"] != c["best_position"]
    noisy = {**JOB, "function": "F7"}
    assert run_stub(noisy)["history"] == run_stub(noisy)["history"]


def test_run_job_solves_the_shifted_problem_it_is_given():
    shift = [10.0, -20.0, 30.0, 0.0, 5.0]
    plain, shifted = run_stub(JOB), run_stub({**JOB, "shift": shift})
    assert shifted["job"]["shift"] == shift
    # the same points are drawn (same seed); only the objective moved
    x = np.asarray(shifted["best_position"])
    assert shifted["best_fitness"] == pytest.approx(float(np.sum((x - shift) ** 2)))
    assert shifted["best_fitness"] != plain["best_fitness"]


def test_main_round_trip(tmp_path):
    jobs = [JOB, {**JOB, "algorithm": "SSA", "seed": 8, "dim": 3}]
    jobs_file, results_file = tmp_path / "jobs.json", tmp_path / "results.json"
    jobs_file.write_text(json.dumps(jobs))
    status = runner.main(
        [str(jobs_file), str(results_file)], import_module=stub_mealpy(), get_benchmark=get_stand_in
    )
    assert status == 0
    results = json.loads(results_file.read_text())
    assert [r["job"]["algorithm"] for r in results] == ["AOA", "SSA"]
    assert results[1]["algorithm_class"] == "mealpy.swarm_based.SSO.OriginalSSO"
    assert len(results[1]["best_position"]) == 3
    assert results[0]["best_position"] == run_stub(JOB)["best_position"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["jobs.json", "results.json"]


def test_main_failing_job_writes_nothing(tmp_path, capsys):
    jobs_file, results_file = tmp_path / "jobs.json", tmp_path / "results.json"
    jobs_file.write_text(json.dumps([JOB, {**JOB, "function": "F99"}]))
    status = runner.main(
        [str(jobs_file), str(results_file)], import_module=stub_mealpy(), get_benchmark=get_stand_in
    )
    assert status == 1
    assert not results_file.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["jobs.json"]
    err = capsys.readouterr().err
    assert "job 1" in err and "F99" in err


def test_main_checks_every_job_before_running_any(tmp_path, capsys):
    jobs_file = tmp_path / "jobs.json"
    jobs_file.write_text(json.dumps([JOB, {**JOB, "pop_size": -1}]))
    calls = []

    def counting_benchmark(name, dim):
        calls.append(name)
        return get_stand_in(name, dim)

    assert (
        runner.main(
            [str(jobs_file), str(tmp_path / "r.json")],
            import_module=stub_mealpy(),
            get_benchmark=counting_benchmark,
        )
        == 1
    )
    assert calls == [] and "job 1" in capsys.readouterr().err


def test_describe_reads_constructor_defaults(tmp_path):
    out = tmp_path / "algorithms.json"
    assert runner.main(["--describe", str(out)], import_module=stub_mealpy()) == 0
    described = json.loads(out.read_text())
    assert set(described) == set(MEALPY_ALGORITHMS)
    assert described["AOA"]["error"] is None
    assert described["AOA"]["defaults"] == {}  # the stub's __init__ has no defaults


# --------------------------------------------------------------- environment


def test_read_env_marker_accepts_only_a_finished_env(tmp_path):
    env = fake_env(tmp_path, "exit 0")
    assert read_env_marker(env)["format"] == MARKER_FORMAT
    (env / MARKER_NAME).write_text(json.dumps({"format": MARKER_FORMAT, "requirements": ["mealpy==2.5.4"]}))
    assert read_env_marker(env) is None
    (env / MARKER_NAME).write_text("{ half-writ")
    assert read_env_marker(env) is None
    (env / MARKER_NAME).unlink()
    assert read_env_marker(env) is None
    assert read_env_marker(tmp_path / "nowhere") is None


def test_ensure_returns_at_once_for_a_finished_env(tmp_path, monkeypatch):
    env = fake_env(tmp_path, "exit 0")

    def no_subprocess(*args, **kwargs):
        raise AssertionError("a finished environment needs no subprocess")

    monkeypatch.setattr(subprocess, "run", no_subprocess)
    assert ensure_mealpy_env(env) == env.absolute()


def test_ensure_refuses_to_clear_a_directory_that_is_not_an_env(tmp_path):
    (tmp_path / "notes.txt").write_text("keep me")
    with pytest.raises(RuntimeError, match="not a virtual environment"):
        ensure_mealpy_env(tmp_path)
    assert (tmp_path / "notes.txt").read_text() == "keep me"


def test_run_mealpy_checks_jobs_and_env_first(tmp_path):
    with pytest.raises(ValueError, match="seed"):
        run_mealpy([{**JOB, "seed": -1}], tmp_path / "nowhere")
    with pytest.raises(RuntimeError, match="ensure_mealpy_env"):
        run_mealpy([JOB], tmp_path / "nowhere")
    assert run_mealpy([], tmp_path / "nowhere") == []


@pytest.mark.slow
def test_run_mealpy_surfaces_the_runner_stderr(tmp_path):
    env = fake_env(tmp_path, 'echo "Traceback: something broke in the runner" >&2\nexit 3')
    with pytest.raises(RuntimeError, match=r"exit code 3(.|\n)*something broke in the runner"):
        run_mealpy([JOB], env)


@pytest.mark.slow
def test_run_mealpy_stops_a_runner_that_hangs(tmp_path):
    env = fake_env(tmp_path, "exec sleep 30")
    with pytest.raises(RuntimeError, match=r"did not finish within 0\.5 s"):
        run_mealpy([JOB], env, timeout=0.5)


@pytest.mark.slow
def test_runner_subprocess_sees_this_package_only(tmp_path):
    """The child gets our island_aoa and nothing else from our path (here the
    child is this interpreter, which has no mealpy, so the job itself fails)."""
    env = fake_env(tmp_path, f'exec "{sys.executable}" "$@"')
    with pytest.raises(RuntimeError) as info:
        run_mealpy([JOB], env)
    message = str(info.value)
    assert "reproduction._mealpy_runner" in message
    assert "job 0" in message and "mealpy" in message


# ------------------------------------------------------- real mealpy (opt-in)

REAL_ENV = os.environ.get("ISLAND_AOA_MEALPY_ENV")
needs_real_env = pytest.mark.skipif(
    not (REAL_ENV and read_env_marker(REAL_ENV)),
    reason="set ISLAND_AOA_MEALPY_ENV to an environment made by ensure_mealpy_env to run mealpy itself",
)

_IN_ENV = """\
import json, sys
import numpy as np
from reproduction._mealpy_runner import run_jobs

class Sphere:
    noisy = False
    def __init__(self, dim):
        self.bounds = (np.full(dim, -100.0), np.full(dim, 100.0))
    def evaluate(self, X):
        return np.sum(X ** 2, axis=1)

jobs = json.loads(sys.argv[1])
print(json.dumps(run_jobs(jobs, get_benchmark=lambda name, dim: Sphere(dim))))
"""


@pytest.mark.slow
@needs_real_env
def test_real_registry_matches_mealpy_defaults():
    described = bridge.inspect_mealpy_algorithms(REAL_ENV)
    for key, algorithm in MEALPY_ALGORITHMS.items():
        assert described[key]["error"] is None, key
        assert described[key]["path"] == algorithm.path
        defaults = described[key]["defaults"]
        assert {k: defaults[k] for k in algorithm.params} == dict(algorithm.params), key


@pytest.mark.slow
@needs_real_env
def test_real_mealpy_on_a_stand_in_sphere(tmp_path):
    jobs = [
        {**JOB, "params": {"miu": 0.499}},
        {**JOB, "params": {"miu": 0.499}},
        {**JOB, "seed": 4, "params": {"miu": 0.499}},
    ]
    package_root = bridge._expose_package(tmp_path)
    proc = subprocess.run(
        [str(bridge._venv_python(Path(REAL_ENV))), "-c", _IN_ENV, json.dumps(jobs)],
        cwd=tmp_path,
        env=bridge._child_environment(package_root),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    a, b, c = json.loads(proc.stdout)
    assert a["versions"]["mealpy"] == bridge.MEALPY_VERSION
    assert a["versions"]["numpy"].startswith("1.")
    assert a["nfev"] == 10 * (7 + 1) and a["mealpy_nfe"] == a["nfev"] + 1
    assert len(a["history"]) == 7 and a["best_fitness"] == a["history"][-1]
    assert all(x >= y for x, y in itertools.pairwise(a["history"]))
    assert a["best_fitness"] == pytest.approx(float(np.sum(np.square(a["best_position"]))))
    assert a["best_position"] == b["best_position"] and a["history"] == b["history"]
    assert a["best_position"] != c["best_position"]


@pytest.mark.slow
@needs_real_env
def test_real_run_mealpy_on_the_package_benchmark():
    if importlib.util.find_spec("island_aoa.benchmarks") is None:
        pytest.skip("island_aoa.benchmarks is not there yet")
    [result] = run_mealpy([{**JOB, "function": "F1"}], REAL_ENV, timeout=120)
    assert result["nfev"] == 10 * (7 + 1)
    assert np.isfinite(result["best_fitness"])
