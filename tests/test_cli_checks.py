"""The command line checks every option before it works: one line, exit status 2, nothing planned or written."""

import os
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import pytest

from island_aoa.cli import available_memory, main, memory_estimate


def run_cli(argv, capsys):
    """``(exit status, stdout, stderr)`` of ``island-aoa argv``, run in this process."""
    start = time.monotonic()
    with pytest.raises(SystemExit) as info:
        main(argv)
    out, err = capsys.readouterr()
    assert time.monotonic() - start < 5, "refused only after working"
    return info.value.code, out, err


def refused(argv, capsys, match):
    status, out, err = run_cli(argv, capsys)
    assert status == 2, (status, out, err)
    assert out == "", "it started working before refusing"
    assert err.count("\n") == 1 and err.startswith("island-aoa"), err
    assert match in err, err
    return err


def read_only_place(tmp_path):
    """A directory this process cannot write in (root writes everywhere but in /sys and /proc)."""
    if os.geteuid() != 0:
        folder = tmp_path / "read-only"
        folder.mkdir()
        folder.chmod(0o555)
        return folder
    for candidate in ("/sys", "/proc"):
        try:
            with tempfile.TemporaryFile(dir=candidate):
                pass
        except OSError:
            return Path(candidate)
    pytest.skip("no directory here refuses a write")


@pytest.mark.parametrize("where", ["a file", "under a file", "read-only", "read-only, to create"])
def test_plan_refuses_an_unwritable_out_before_planning(tmp_path, capsys, where):
    a_file = tmp_path / "taken"
    a_file.write_text("keep me")
    out = {
        "a file": a_file,
        "under a file": a_file / "sub",
        "read-only": read_only_place(tmp_path),
        "read-only, to create": read_only_place(tmp_path) / "new" / "deeper",
    }[where]
    err = refused(["plan", "--quiet", "--out", str(out)], capsys, f"--out: {out}")
    assert {"a file": "exists and is not a directory", "under a file": f"{a_file} is not a directory"}.get(
        where, "is not writable"
    ) in err
    assert a_file.read_text() == "keep me"


def test_an_out_that_can_be_created_passes_the_check_and_is_not_created_by_it(tmp_path):
    from island_aoa.cli import _writable_directory_problem

    out = tmp_path / "new" / "results"
    assert _writable_directory_problem(out) is None and not (tmp_path / "new").exists()
    assert _writable_directory_problem(tmp_path) is None


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (
            ["plan", "--pop-size", "1"],
            "--pop-size must be an integer >= 8; got 1 (2 points on each of up to 4",
        ),
        (["plan", "--pop-size", "3"], "--pop-size must be an integer >= 8; got 3"),
        (["plan", "--seeding", "random", "--pop-size", "10"], "--pop-size must be a multiple of 4"),
        (
            ["plan", "--seeding", "random", "--method", "pso", "--pop-size", "1"],
            "--pop-size must be an integer >= 2",
        ),
        (["plan", "--seed", "-1"], "--seed must be an integer >= 0; got -1"),
        (
            ["plan", "--workers", "0"],
            "--workers must be -1 (one process per island) or an integer >= 1; got 0",
        ),
        (["plan", "--workers", "-3"], "--workers must be -1"),
        (["plan", "--waypoints", "5", "0"], "--waypoints must be an integer >= 1; got 0"),
        (["plan", "--robot-radius", "-0.5"], "--robot-radius must be a finite real number >= 0; got -0.5"),
        (["plan", "--robot-radius", "nan"], "--robot-radius must be a finite real number >= 0; got nan"),
        (["plan", "--robot-radius", "inf"], "--robot-radius must be a finite real number"),
        (["plan", "--max-curvature", "0"], "--max-curvature must be a finite real number > 0"),
        (["plan", "--maxiter", "0"], "--maxiter must be an integer >= 1; got 0"),
        (["plan", "--pop-size", "x"], "argument --pop-size: invalid int value: 'x'"),
        (
            ["minimize", "F1", "--pop-size", "3"],
            "--pop-size must be an integer >= 8; got 3 (2 points on each of apaoa's",
        ),
        (
            ["minimize", "F1", "--pop-size", "1", "--method", "ga"],
            "--pop-size must be an integer >= 2; got 1",
        ),
        (["minimize", "F1", "--pop-size", "42"], "--pop-size must be a multiple of 4"),
        (["minimize", "F1", "--maxiter", "0"], "--maxiter must be an integer >= 1"),
        (["minimize", "F1", "--dim", "0"], "--dim must be an integer >= 1; got 0"),
        (["minimize", "F1", "--dim", "-2"], "--dim must be an integer >= 1"),
        (["minimize", "F1", "--workers", "9"], "<= 4, the number of islands; got 9"),
        (["minimize", "F1", "--seed", "-5"], "--seed must be an integer >= 0"),
        (["minimize", "F14", "--dim", "3"], "fixed dimension 2"),
        (["minimize", "F1", "--dim", "1.5"], "invalid int value: '1.5'"),
    ],
)
def test_every_numeric_option_is_checked_with_its_own_message(argv, match, capsys):
    refused([*argv, "--no-plot"] if argv[0] == "plan" else argv, capsys, match)


def test_a_run_larger_than_the_memory_available_is_refused_with_its_estimate(capsys):
    err = refused(["minimize", "F1", "--dim", "100000000"], capsys, "needs about 417 GiB of memory;")
    assert "is available (lower --dim or --pop-size)" in err


def test_the_memory_available_is_read_and_positive():
    have = available_memory()
    assert have is not None and have > 0
    with open("/proc/meminfo") as handle:
        total = int(next(line for line in handle if line.startswith("MemTotal:")).split()[1]) * 1024
    assert have <= total


# the run's own allocations, traced (numpy reports its arrays to tracemalloc): a resident-set
# high-water mark mixes in the interpreter's imports and the allocator's timing
PEAK = textwrap.dedent(
    """
    import sys, tracemalloc
    from island_aoa import get_benchmark, minimize
    method, pop, dim = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    problem = get_benchmark("F1", dim)
    tracemalloc.start()
    minimize(problem, method=method, pop_size=pop, maxiter=2, seed=0)
    print(tracemalloc.get_traced_memory()[1])
    """
)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("method", "pop", "islands"), [("apaoa", 40, 4), ("pso", 40, 1), ("ga", 40, 1), ("aco", 20, 1)]
)
def test_the_memory_estimate_covers_the_measured_peak(method, pop, islands):
    dim = 50_000
    run = subprocess.run(
        [sys.executable, "-c", PEAK, method, str(pop), str(dim)], capture_output=True, text=True, timeout=120
    )
    assert run.returncode == 0, run.stderr
    peak, estimate = int(run.stdout), memory_estimate(method, pop, dim, islands)
    assert peak <= estimate < 4 * peak, (peak, estimate)
