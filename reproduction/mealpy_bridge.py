"""Run ``mealpy`` optimisers in a virtual environment of their own.

``mealpy`` 3.0.3 pins ``numpy<=1.26.0`` while this package runs on numpy 2,
so the two never share an interpreter.  :func:`ensure_mealpy_env` builds a
virtual environment holding mealpy (once; later calls are instant) and
:func:`run_mealpy` sends it a list of jobs as a JSON file and reads the
results back from another, written by
:mod:`reproduction._mealpy_runner` inside that environment.

How the environment sees our benchmarks
---------------------------------------
The runner must evaluate exactly the benchmark definitions of the calling
package.  Rather than ``pip install`` a copy of ``island_aoa`` into the
environment (a snapshot that goes stale the moment ``benchmarks.py`` changes,
and that needs a build backend at install time), every run exposes the
caller's own ``island_aoa`` directory to the child on ``PYTHONPATH``: a
temporary directory holding only a link to (or, where links are not allowed,
a copy of) that directory.  Only the package itself is exposed, never the
directory it sits in, which may be a ``site-packages`` full of numpy 2
libraries that would shadow the environment's own.  Whatever
``island_aoa/__init__.py`` imports must therefore exist in the environment:
mealpy brings numpy, scipy and matplotlib, and :data:`ENV_REQUIREMENTS` adds
``multiprocess``.

This module imports only the standard library, so the runner can use its
registry and job checks under mealpy's numpy.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

from island_aoa.atomic import write_json

__all__ = [
    "ENV_REQUIREMENTS",
    "MEALPY_ALGORITHMS",
    "MEALPY_VERSION",
    "PAPER_PEERS",
    "PEER_CODE",
    "MealpyAlgorithm",
    "ensure_mealpy_env",
    "inspect_mealpy_algorithms",
    "read_env_marker",
    "resolve_algorithm",
    "run_mealpy",
    "validate_job",
]

MEALPY_VERSION = "3.0.3"
#: What ``pip`` installs into the environment; pip picks the numpy mealpy accepts.
ENV_REQUIREMENTS: tuple[str, ...] = (f"mealpy=={MEALPY_VERSION}", "multiprocess>=0.70.15")
#: Written last, so an interrupted install is never taken for a finished one.
MARKER_NAME = "island-aoa-mealpy-env.json"
MARKER_FORMAT = 1
RUNNER_MODULE = "reproduction._mealpy_runner"
_TAIL_LINES = 40


@dataclass(frozen=True)
class MealpyAlgorithm:
    """Where a mealpy optimiser lives and the parameters we pass it.

    Parameters
    ----------
    module, class_name : str
        ``importlib.import_module(module).<class_name>`` is the optimiser.
    params : mapping
        Constructor arguments besides ``epoch`` and ``pop_size``.  They are
        mealpy 3.0.3's own defaults, written out so that a table states what
        ran; a job's ``params`` override them.
    note : str
        What a reader of a comparison table should know about this entry.
    """

    module: str
    class_name: str
    params: Mapping[str, Any] = field(default_factory=dict)
    note: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "params", MappingProxyType(dict(self.params)))

    @property
    def path(self) -> str:
        """The dotted path ``module.class_name``."""
        return f"{self.module}.{self.class_name}"


#: Our names for the mealpy optimisers used in the comparisons.
MEALPY_ALGORITHMS: dict[str, MealpyAlgorithm] = {
    "AOA": MealpyAlgorithm(
        "mealpy.math_based.AOA",
        "OriginalAOA",
        {"alpha": 5, "miu": 0.5, "moa_min": 0.2, "moa_max": 0.9},
        "mealpy's defaults. With miu=0.5 and bounds symmetric about 0, "
        "(ub - lb) * miu + lb is exactly 0, so every candidate coordinate is 0 or the "
        "best's own and the origin is found at once: pass the paper's miu=0.499. "
        "mealpy takes alpha as an integer in [2, 10] (a float is truncated), miu in "
        "[0.1, 2], moa_min in (0, 0.41) and moa_max in (0.41, 1.0): moa_max=1.0 is "
        "rejected",
    ),
    "ALO": MealpyAlgorithm("mealpy.swarm_based.ALO", "OriginalALO", {}, "ant lion optimiser"),
    "SSA": MealpyAlgorithm(
        "mealpy.swarm_based.SSO",
        "OriginalSSO",
        {},
        "salp swarm algorithm; mealpy's own SSA module is the sparrow search",
    ),
    "MVO": MealpyAlgorithm(
        "mealpy.physics_based.MVO",
        "OriginalMVO",
        {"wep_min": 0.2, "wep_max": 1.0},
        "multi-verse optimiser",
    ),
    "SCA": MealpyAlgorithm("mealpy.math_based.SCA", "OriginalSCA", {}, "sine cosine algorithm"),
    "MFO": MealpyAlgorithm("mealpy.swarm_based.MFO", "OriginalMFO", {}, "moth-flame optimisation"),
    "DA": MealpyAlgorithm(
        "mealpy.swarm_based.DO",
        "OriginalDO",
        {},
        "dragonfly algorithm (mealpy calls it DO); it also evaluates every step "
        "vector as if it were a position, so it makes 2 * pop_size evaluations an "
        "epoch: compare it at equal nfev, not equal epochs",
    ),
    "IMODE": MealpyAlgorithm(
        "mealpy.sota_based.IMODE",
        "OriginalIMODE",
        {"memory_size": 5, "archive_size": 20},
        "improved multi-operator DE, standing in for MTDE (which mealpy does not have): "
        "three mutation operators, each member's drawn from shares that are then credited "
        "with the improvements of a second, independent draw, so the shares follow noise; "
        "F and CR adapted from memories (no fixed F = 0.5, CR = 0.8); archive_size raised "
        "to pop_size by the code",
    ),
    "L-SHADE": MealpyAlgorithm(
        "mealpy.evolutionary_based.SHADE",
        "L_SHADE",
        {"miu_f": 0.5, "miu_cr": 0.5},
        "success-history adaptive DE; mealpy 3.0.3 computes the linearly reduced "
        "population size but goes on making pop_size trial vectors an epoch",
    ),
    "JADE": MealpyAlgorithm(
        "mealpy.evolutionary_based.DE",
        "JADE",
        {"miu_f": 0.5, "miu_cr": 0.5, "pt": 0.1, "ap": 0.1},
        "adaptive DE with an optional archive",
    ),
}

#: The peers of the paper's comparison table and the entry that stands in for each.
PAPER_PEERS: dict[str, str] = {
    "ALO": "ALO",
    "SSA": "SSA",
    "MVO": "MVO",
    "SCA": "SCA",
    "MFO": "MFO",
    "DA": "DA",
    "MTDE": "IMODE",
}

#: What each peer's code does in mealpy 3.0.3 (read from its source), and its settings as run, beside
#: the paper's Table 7 (``reproduction.paper.PAPER_TABLE_7``); keyed by our name.  "Greedy": a member
#: keeps the better of its old and new position, which mealpy's sequential mode does for every one of
#: these but ALO (which keeps the best ``pop_size`` of antlions and ants, and the elite).
PEER_CODE: dict[str, tuple[str, str]] = {
    "ALO": (
        "each ant is the mean of two random walks, about an antlion picked by roulette wheel and about "
        "the elite, in a box shrunk by a ratio I that grows from 1 to 10^6 over the run; every walk is "
        "drawn over all the epochs, coordinate by coordinate",
        "no parameters",
    ),
    "SSA": (
        "the first half of the (sorted) population moves to best ± c1·((ub − lb)·c2 + lb), the rest "
        "to the mean of itself and the member before it; greedy",
        "c1 = 2·exp(−(4t/T)²): from 2 to about 0, not linearly",
    ),
    "MVO": (
        "a coordinate is copied from a member picked by roulette wheel with a probability set by the "
        "member's normalised fitness, and with probability WEP set to best ± TDR·U(lb, ub); greedy",
        "WEP from 0.2 to 1 linearly, TDR = 1 − t^(1/6)/T^(1/6) (p = 6 fixed in the code)",
    ),
    "SCA": (
        "per coordinate x + r1·sin(r2)·abs(r3·best − x) or the cosine form, r1 = a(1 − t/T), "
        "r2 in [0, 2π), r3 in [0, 2); greedy",
        "a = 2 (fixed in the code)",
    ),
    "MFO": (
        "each moth spirals about its flame (the population sorted; moths beyond the flame count about "
        "the best), D·e^(bt)·cos(2πt) + flame, t in [a, 1]; the flame count falls from pop_size to 1; "
        "greedy",
        "b = 1; a from −1 to −2 linearly (fixed in the code)",
    ),
    "DA": (
        "separation, alignment, cohesion, food and enemy terms with random weights 2·rand·c, c from 0.1 "
        "to 0 over the first half, inertia w from 0.9 to 0.4; a dragonfly without neighbours steps by a "
        "Lévy draw times its own position; every step vector is also evaluated as a position (2 · "
        "pop_size evaluations an epoch); greedy on positions and on steps",
        "step limit (ub − lb)/10; neighbourhood radius (ub − lb)/4 + 2(ub − lb)t/T, growing",
    ),
    "IMODE": (
        "three mutation operators (current-to-pbest with and without the archive, and "
        "F·x_r1 + F·(x_pbest − x_r3), which scales a member's position by F); each member's operator "
        "is drawn from shares, and the shares are then credited with the improvements of the members "
        "of a second, independent draw, so they follow noise, not the operators' success; binomial "
        "(40 %) or exponential crossover; one of three bound repairs drawn each epoch; greedy; the "
        "population stays at pop_size",
        "F from a Cauchy draw and CR from a normal draw about memories (size 5) that start at 0.5 and "
        "follow the successful values; archive_size = 20 passed, raised to pop_size = 40 by the code",
    ),
}

_JOB_REQUIRED = ("algorithm", "function", "pop_size", "epochs", "seed")
_JOB_OPTIONAL = ("dim", "params", "shift")


# --------------------------------------------------------------------------- jobs


def resolve_algorithm(name: str) -> tuple[str, MealpyAlgorithm]:
    """Look up an algorithm by our name (``"AOA"``) or mealpy's class name.

    Parameters
    ----------
    name : str
        A key of :data:`MEALPY_ALGORITHMS`, or the ``class_name`` of exactly
        one of its entries (``"OriginalAOA"``).

    Returns
    -------
    key : str
        The registry key.
    algorithm : MealpyAlgorithm

    Examples
    --------
    >>> resolve_algorithm("OriginalAOA")[0]
    'AOA'
    """
    if name in MEALPY_ALGORITHMS:
        return name, MEALPY_ALGORITHMS[name]
    matches = [k for k, a in MEALPY_ALGORITHMS.items() if a.class_name == name]
    if len(matches) == 1:
        return matches[0], MEALPY_ALGORITHMS[matches[0]]
    raise ValueError(
        f"unknown mealpy algorithm {name!r}; use one of {sorted(MEALPY_ALGORITHMS)} "
        f"(or the class name of one of them)"
    )


def _positive_int(job: Mapping[str, Any], key: str, *, allow_none: bool = False) -> int | None:
    value = job.get(key)
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ValueError(f"job {key!r} must be a positive integer; got {value!r}")
    return value


def validate_job(job: Mapping[str, Any]) -> dict[str, Any]:
    """Check one job and return it in normal form.

    Parameters
    ----------
    job : mapping
        ``algorithm`` (see :func:`resolve_algorithm`), ``function`` (a
        benchmark name for ``island_aoa.benchmarks.get_benchmark``),
        ``pop_size``, ``epochs`` and ``seed`` (integers); optionally ``dim``
        (default: the benchmark's own), ``params`` (overrides of the
        algorithm's constructor arguments) and ``shift`` (a list of finite
        numbers, one per coordinate: the problem becomes ``f(x - shift)``).

    Returns
    -------
    dict
        All eight keys (``shift`` None if not given), ``algorithm`` as the
        registry key, JSON-serialisable.

    Raises
    ------
    ValueError
        On a missing or unknown key, or a value of the wrong kind.

    Examples
    --------
    >>> validate_job({"algorithm": "AOA", "function": "F1", "dim": 30,
    ...               "pop_size": 40, "epochs": 500, "seed": 1})["params"]
    {}
    """
    if not isinstance(job, Mapping):
        raise ValueError(f"a job must be a mapping; got {type(job).__name__}")
    missing = [k for k in _JOB_REQUIRED if k not in job]
    unknown = sorted(set(job) - set(_JOB_REQUIRED) - set(_JOB_OPTIONAL))
    if missing or unknown:
        raise ValueError(
            f"job {dict(job)!r}: missing keys {missing}, unknown keys {unknown}; a job has "
            f"{list(_JOB_REQUIRED)} and optionally {list(_JOB_OPTIONAL)}"
        )
    if not isinstance(job["algorithm"], str):
        raise ValueError(f"job 'algorithm' must be a string; got {job['algorithm']!r}")
    key, _ = resolve_algorithm(job["algorithm"])
    if not isinstance(job["function"], str) or not job["function"]:
        raise ValueError(f"job 'function' must be a benchmark name; got {job['function']!r}")
    seed = job["seed"]
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"job 'seed' must be a non-negative integer; got {seed!r}")
    params = job.get("params") or {}
    if not isinstance(params, Mapping) or not all(isinstance(k, str) for k in params):
        raise ValueError(f"job 'params' must be a mapping of parameter names; got {params!r}")
    for reserved in ("epoch", "pop_size"):
        if reserved in params:
            raise ValueError(f"job 'params' may not set {reserved!r}; use the job's own keys")
    shift = job.get("shift")
    if shift is not None:
        if (
            not isinstance(shift, (list, tuple))
            or not shift
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in shift)
            or not all(math.isfinite(v) for v in shift)
        ):
            raise ValueError(f"job 'shift' must be a non-empty list of finite numbers; got {shift!r}")
        dim = job.get("dim")
        if dim is not None and len(shift) != dim:
            raise ValueError(f"job 'shift' has {len(shift)} numbers; 'dim' is {dim}")
        shift = [float(v) for v in shift]
    normal = {
        "algorithm": key,
        "function": job["function"],
        "dim": _positive_int(job, "dim", allow_none=True),
        "pop_size": _positive_int(job, "pop_size"),
        "epochs": _positive_int(job, "epochs"),
        "seed": seed,
        "params": dict(params),
        "shift": shift,
    }
    try:
        json.dumps(normal, allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"job {normal!r} is not JSON-serialisable: {exc}") from exc
    return normal


# --------------------------------------------------------------------- environment


def _venv_python(env_path: Path) -> Path:
    if os.name == "nt":
        return env_path / "Scripts" / "python.exe"
    return env_path / "bin" / "python"


def _tail(text: str, lines: int = _TAIL_LINES) -> str:
    return "\n".join(text.rstrip().splitlines()[-lines:])


def _atomic_write_json(path: Path, data: Any) -> None:
    write_json(path, data)


def read_env_marker(env_path: str | os.PathLike) -> dict[str, Any] | None:
    """The marker of a finished environment at ``env_path``, or ``None``.

    An environment counts as finished only if its marker has the current
    format and requirements and its interpreter is still there.
    """
    env_path = Path(env_path).expanduser().absolute()
    try:
        marker = json.loads((env_path / MARKER_NAME).read_text())
    except (OSError, ValueError):
        return None
    if (
        not isinstance(marker, dict)
        or marker.get("format") != MARKER_FORMAT
        or marker.get("requirements") != list(ENV_REQUIREMENTS)
        or not _venv_python(env_path).exists()
    ):
        return None
    return marker


@contextlib.contextmanager
def _env_lock(env_path: Path) -> Iterator[None]:
    """Hold an exclusive lock so two callers never build one environment at once."""
    try:
        import fcntl
    except ImportError:  # no flock on this platform: callers must not race
        yield
        return
    env_path.parent.mkdir(parents=True, exist_ok=True)
    with open(env_path.parent / f".{env_path.name}.lock", "w") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def _run_step(cmd: Sequence[str], what: str, log: list[str], timeout: float | None, hint: str = "") -> str:
    log.append(f"$ {' '.join(cmd)}")
    try:
        proc = subprocess.run(
            cmd,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            timeout=timeout,
            stdin=subprocess.DEVNULL,
        )
    except subprocess.TimeoutExpired as exc:
        out = exc.output if isinstance(exc.output, str) else (exc.output or b"").decode(errors="replace")
        raise RuntimeError(
            f"could not {what}: no answer after {timeout} s\n--- output tail ---\n{_tail(out)}"
        ) from None
    except OSError as exc:
        raise RuntimeError(f"could not {what}: {exc}") from exc
    log.append(proc.stdout)
    if proc.returncode != 0:
        raise RuntimeError(
            f"could not {what} (exit code {proc.returncode}){hint}\n--- output tail ---\n{_tail(proc.stdout)}"
        )
    return proc.stdout


_PROBE = """\
import importlib, importlib.metadata as md, json, sys
import mealpy
algorithms = json.loads(sys.argv[1])
missing = []
for path in algorithms:
    module, _, name = path.rpartition(".")
    try:
        getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as exc:
        missing.append(f"{path}: {exc}")
versions = {}
for dist in ("mealpy", "numpy", "scipy", "pandas", "matplotlib", "opfunu", "multiprocess"):
    try:
        versions[dist] = md.version(dist)
    except md.PackageNotFoundError:
        versions[dist] = None
print(json.dumps({"python": sys.version.split()[0], "versions": versions,
                  "mealpy_import_version": mealpy.__version__, "missing": missing}))
"""


def ensure_mealpy_env(
    path: str | os.PathLike,
    *,
    python: str | os.PathLike | None = None,
    timeout: float | None = None,
    force: bool = False,
) -> Path:
    """Create, if it is not there yet, a virtual environment holding mealpy.

    The environment gets ``python -m venv``, then ``pip install`` of
    :data:`ENV_REQUIREMENTS` (pip chooses a numpy that mealpy accepts); then
    mealpy and every class of :data:`MEALPY_ALGORITHMS` are imported in it,
    and only then a marker recording the installed versions is written.  A
    directory without that marker (an install that was interrupted or
    failed) is cleared and built again; a finished one returns at once.

    Parameters
    ----------
    path : path-like
        Where the environment lives.  It must not exist, be empty, or be a
        virtual environment: anything else is refused, never cleared.
    python : path-like, optional
        The interpreter to build it from; default ``sys.executable``.  It
        needs Python 3.10-3.12: numpy 1.26.0, the newest mealpy 3.0.3 allows,
        has no wheels for later versions.
    timeout : float, optional
        Seconds allowed for each step (venv creation, pip, verification).
    force : bool
        Rebuild even if the environment is finished.

    Returns
    -------
    Path
        The environment's absolute path.

    Raises
    ------
    RuntimeError
        If a step fails; the message ends with the tail of its output.  The
        full log of a finished build is in ``<path>/install.log``.

    Examples
    --------
    >>> env = ensure_mealpy_env("/tmp/mealpy-env")  # doctest: +SKIP
    >>> read_env_marker(env)["versions"]["mealpy"]  # doctest: +SKIP
    '3.0.3'
    """
    env_path = Path(path).expanduser().absolute()
    if not force and read_env_marker(env_path) is not None:
        return env_path
    base_python = str(python) if python is not None else sys.executable
    with _env_lock(env_path):
        if not force and read_env_marker(env_path) is not None:  # built while we waited
            return env_path
        if env_path.exists():
            if not env_path.is_dir():
                raise RuntimeError(f"{env_path} exists and is not a directory")
            if any(env_path.iterdir()) and not (env_path / "pyvenv.cfg").exists():
                raise RuntimeError(
                    f"{env_path} is a non-empty directory that is not a virtual "
                    f"environment; refusing to clear it. Choose another path."
                )
        with contextlib.suppress(FileNotFoundError):
            (env_path / MARKER_NAME).unlink()

        log: list[str] = []
        _run_step(
            [base_python, "-m", "venv", "--clear", str(env_path)],
            f"create a virtual environment at {env_path} with {base_python}",
            log,
            timeout,
        )
        py = str(_venv_python(env_path))
        _run_step(
            [py, "-m", "pip", "install", "--no-input", "--disable-pip-version-check", *ENV_REQUIREMENTS],
            f"pip install {' '.join(ENV_REQUIREMENTS)} into {env_path}",
            log,
            timeout,
            hint=(
                " -- mealpy 3.0.3 needs numpy<=1.26.0, which has wheels for "
                "Python 3.9-3.12 only; pass python= such an interpreter if this one is newer"
            ),
        )
        paths = json.dumps(sorted({a.path for a in MEALPY_ALGORITHMS.values()}))
        out = _run_step([py, "-c", _PROBE, paths], f"import mealpy in {env_path}", log, timeout)
        (env_path / "install.log").write_text("\n".join(log))
        try:
            probe = json.loads(out.strip().splitlines()[-1])
        except (ValueError, IndexError):
            raise RuntimeError(f"could not read the versions probe in {env_path}:\n{_tail(out)}") from None
        if probe["missing"]:
            raise RuntimeError(
                f"mealpy in {env_path} lacks optimisers of MEALPY_ALGORITHMS:\n" + "\n".join(probe["missing"])
            )
        marker = {
            "format": MARKER_FORMAT,
            "requirements": list(ENV_REQUIREMENTS),
            "base_python": base_python,
            "python": probe["python"],
            "versions": probe["versions"],
            "algorithms_verified": json.loads(paths),
        }
        _atomic_write_json(env_path / MARKER_NAME, marker)
    return env_path


# ------------------------------------------------------------------------- running


def _ready_python(env_path: str | os.PathLike) -> Path:
    env = Path(env_path).expanduser().absolute()
    if read_env_marker(env) is None:
        raise RuntimeError(
            f"{env} is not a finished mealpy environment (no valid {MARKER_NAME}); "
            f"call ensure_mealpy_env({str(env)!r}) first"
        )
    return _venv_python(env)


def _expose_package(into: Path) -> Path:
    """A directory that holds only the ``island_aoa`` package and this harness, for the child's path."""
    import island_aoa

    root = into / "pkgroot"
    root.mkdir()
    for package_dir in (Path(island_aoa.__file__).resolve().parent, Path(__file__).resolve().parent):
        target = root / package_dir.name
        try:
            os.symlink(package_dir, target, target_is_directory=True)
        except OSError:  # links not permitted here
            shutil.copytree(package_dir, target, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    return root


def _child_environment(package_root: Path) -> dict[str, str]:
    env = {
        k: v
        for k, v in os.environ.items()
        if k not in ("PYTHONPATH", "PYTHONHOME", "PYTHONSTARTUP", "PYTHONSAFEPATH")
    }
    env["PYTHONPATH"] = str(package_root)
    env["PYTHONNOUSERSITE"] = "1"  # the user's numpy 2 must not shadow mealpy's
    env["PYTHONDONTWRITEBYTECODE"] = "1"  # leave the caller's source tree untouched
    return env


def _run_runner(
    env_path: str | os.PathLike, args: Sequence[str], timeout: float | None, workdir: Path
) -> None:
    py = _ready_python(env_path)
    package_root = _expose_package(workdir)
    cmd = [str(py), "-m", RUNNER_MODULE, *args]
    try:
        proc = subprocess.run(
            cmd,
            cwd=workdir,
            env=_child_environment(package_root),
            stdin=subprocess.DEVNULL,
            capture_output=True,
            text=True,
            timeout=timeout,
        )
    except subprocess.TimeoutExpired as exc:
        err = exc.stderr if isinstance(exc.stderr, str) else (exc.stderr or b"").decode(errors="replace")
        raise RuntimeError(
            f"the mealpy runner did not finish within {timeout} s and was stopped\n"
            f"--- stderr tail ---\n{_tail(err)}"
        ) from None
    if proc.returncode != 0:
        raise RuntimeError(
            f"the mealpy runner failed (exit code {proc.returncode}): {' '.join(cmd)}\n"
            f"--- stderr tail ---\n{_tail(proc.stderr)}"
        )


def run_mealpy(
    jobs: Sequence[Mapping[str, Any]],
    env_path: str | os.PathLike,
    timeout: float | None = None,
) -> list[dict[str, Any]]:
    """Run mealpy optimisers on our benchmarks inside the mealpy environment.

    Parameters
    ----------
    jobs : sequence of mapping
        See :func:`validate_job`, e.g. ``{"algorithm": "AOA", "function":
        "F1", "dim": 30, "pop_size": 40, "epochs": 500, "seed": 1}``.  All
        are checked before anything starts.
    env_path : path-like
        An environment made by :func:`ensure_mealpy_env`.
    timeout : float, optional
        Seconds allowed for the whole batch.

    Returns
    -------
    list of dict
        One per job, in order: ``job`` (normal form), ``algorithm_class``,
        ``params`` (what was passed), ``mealpy_parameters`` (what mealpy
        kept after its own checks), ``best_fitness``, ``best_position``,
        ``history`` (best-so-far after each epoch), ``nfev`` (calls of the
        objective, counted by a wrapper), ``mealpy_nfe`` (mealpy's own
        count), ``min_evaluated`` (the least value the objective returned),
        ``solve_time`` (seconds of ``solve()`` by ``time.perf_counter`` in
        the environment) and ``versions`` (python, mealpy, numpy).

    Raises
    ------
    ValueError
        If a job is malformed.
    RuntimeError
        If the environment is not finished, or the runner fails or times
        out; the message ends with the tail of its stderr.

    Examples
    --------
    >>> env = ensure_mealpy_env("/tmp/mealpy-env")  # doctest: +SKIP
    >>> [r] = run_mealpy([{"algorithm": "AOA", "function": "F1", "dim": 30,
    ...                    "pop_size": 40, "epochs": 500, "seed": 1}], env)  # doctest: +SKIP
    >>> r["nfev"]  # doctest: +SKIP
    20041
    """
    normal = [validate_job(job) for job in jobs]
    if not normal:
        return []
    with tempfile.TemporaryDirectory(prefix="island_aoa-mealpy-") as tmp:
        workdir = Path(tmp)
        jobs_file, results_file = workdir / "jobs.json", workdir / "results.json"
        jobs_file.write_text(json.dumps(normal, indent=1))
        _run_runner(env_path, [str(jobs_file), str(results_file)], timeout, workdir)
        try:
            results = json.loads(results_file.read_text())
        except (OSError, ValueError) as exc:
            raise RuntimeError(f"the mealpy runner left no readable results: {exc}") from exc
    if not isinstance(results, list) or len(results) != len(normal):
        raise RuntimeError(
            f"the mealpy runner returned {len(results) if isinstance(results, list) else results!r} "
            f"results for {len(normal)} jobs"
        )
    return results


def inspect_mealpy_algorithms(
    env_path: str | os.PathLike, timeout: float | None = 120
) -> dict[str, dict[str, Any]]:
    """Import every entry of :data:`MEALPY_ALGORITHMS` in the environment.

    Returns
    -------
    dict
        Per registry key: ``path`` (the class's dotted path as imported),
        ``defaults`` (its constructor's default arguments, read with
        :func:`inspect.signature`) and ``error`` (``None``, or why it did not
        import).
    """
    with tempfile.TemporaryDirectory(prefix="island_aoa-mealpy-") as tmp:
        workdir = Path(tmp)
        out = workdir / "algorithms.json"
        _run_runner(env_path, ["--describe", str(out)], timeout, workdir)
        return json.loads(out.read_text())
