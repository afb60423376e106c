"""The scaling study's analysis: the fit recovers known constants, the break-even cost is where times meet."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from reproduction.cluster_scaling import (
    INTERVAL,
    ISLAND_SIZE,
    BusyRows,
    break_even,
    cluster_page_section,
    fit_models,
    format_report,
    refit,
    save_study,
)

TRUE = dict(a=1.2, s0=2e-3, c0=15e-3, c1=9e-3, w=1.6)


def synthetic_rows():
    rows = []
    for t in (1e-7, 1e-4, 1e-3, 1e-2):
        for islands in (2, 4, 8):
            maxiter = 100
            epochs = maxiter // INTERVAL
            E, R = islands * ISLAND_SIZE * (maxiter + 1), epochs + 1
            serial = TRUE["a"] * E * t + R * TRUE["s0"]
            cluster = R * (TRUE["c0"] + TRUE["c1"] * islands) + E * t / TRUE["w"]
            rows.append(
                {
                    "islands": islands,
                    "units": 0,
                    "t_eval": t,
                    "maxiter": maxiter,
                    "epochs": epochs,
                    "rounds": R,
                    "evaluations": E,
                    "serial": [serial, serial * 1.1],
                    "cluster": [cluster * 1.2, cluster],
                    "serial_cpu": [1.0, 1.0],
                    "cluster_cpu": [2.0, 2.0],
                }
            )
    return rows


def test_the_fit_recovers_the_constants_of_exact_data():
    model = fit_models(synthetic_rows())
    for k, v in TRUE.items():
        assert model[k] == pytest.approx(v, rel=1e-9)
    assert model["p"] == pytest.approx(TRUE["a"] * TRUE["w"])


@pytest.mark.parametrize("islands", [2, 4, 8])
def test_at_the_break_even_cost_both_backends_take_as_long(islands):
    model = fit_models(synthetic_rows())
    t = break_even(model, islands)  # in-process cost per evaluation
    per_epoch_evals = islands * ISLAND_SIZE * INTERVAL
    serial = per_epoch_evals * t + model["s0"]
    cluster = model["c0"] + model["c1"] * islands + per_epoch_evals * t / model["p"]
    assert serial == pytest.approx(cluster)
    expected = (TRUE["c0"] + TRUE["c1"] * islands - TRUE["s0"]) / (
        per_epoch_evals * (1 - 1 / (TRUE["a"] * TRUE["w"]))
    )
    assert t == pytest.approx(expected)


def test_no_break_even_without_a_speed_up():
    model = dict(fit_models(synthetic_rows()), p=0.9)
    assert break_even(model, 4) == float("inf")


def test_report_and_refit():
    study = refit({"workers": 2, "repeats": 2, "rows": synthetic_rows(), "break_even_islands": [2, 4, 8]})
    text = format_report(study)
    assert "T_cluster = R * (15.0 ms + 9.00 ms * islands) + E * t / 1.92" in text
    assert "per-epoch overhead, 4 islands" in text and "break-even in-process cost" in text
    assert set(study["break_even_s"]) == {"2", "4", "8"}


def test_busy_objective_is_a_sphere():
    X = np.array([[1.0, 2.0], [0.0, -3.0]])
    np.testing.assert_array_equal(BusyRows(1000)(X), [5.0, 9.0])


@pytest.mark.slow
def test_script_refits_saved_measurements(tmp_path):
    saved = tmp_path / "in.json"
    saved.write_text(
        json.dumps({"workers": 2, "repeats": 2, "rows": synthetic_rows(), "break_even_islands": [4]})
    )
    root = Path(__file__).resolve().parent.parent
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(root), os.environ.get("PYTHONPATH", "")]),
        "MPLBACKEND": "Agg",
    }
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "reproduction.cluster_scaling",
            "--refit",
            str(saved),
            "--out-dir",
            str(tmp_path / "out"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
    )
    assert proc.returncode == 0, proc.stderr
    assert "break-even in-process cost per evaluation (leave-one-out range): 4 islands:" in proc.stdout
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [
        "cluster-scaling.json",
        "cluster-scaling.md",
        "cluster-scaling.png",
    ]


def test_exact_data_has_no_residuals_and_a_leave_one_out_range_of_one_point():
    study = refit({"workers": 2, "repeats": 2, "rows": synthetic_rows(), "break_even_islands": [2, 4, 8]})
    assert max(map(abs, study["model"]["cluster_residuals"])) < 1e-9
    for I in (2, 4, 8):
        lo, hi = study["break_even_range_s"][str(I)]
        assert lo == pytest.approx(hi) == pytest.approx(study["break_even_s"][str(I)])


def test_a_noisy_configuration_widens_the_break_even_range():
    rows = synthetic_rows()
    rows[5]["cluster"] = [c * 3 for c in rows[5]["cluster"]]  # one badly disturbed measurement
    study = refit({"workers": 2, "repeats": 2, "rows": rows, "break_even_islands": [4]})
    lo, hi = study["break_even_range_s"]["4"]
    assert lo < study["break_even_s"]["4"] < hi or hi == float("inf")


def test_the_cluster_page_is_generated_between_its_markers(tmp_path):
    study = refit({"workers": 2, "repeats": 2, "rows": synthetic_rows(), "break_even_islands": [2, 4]})
    page = tmp_path / "cluster.md"
    page.write_text(
        "intro\n<!-- cluster-scaling:begin -->\nold figures\n<!-- cluster-scaling:end -->\noutro\n"
    )
    written = save_study(study, tmp_path)
    assert page in written
    text = page.read_text()
    assert "old figures" not in text and text.startswith("intro\n") and text.endswith("outro\n")
    assert cluster_page_section(study) in text
    assert "leave-one-out range" in text and "T_cluster = R · (15.0 ms + 9.00 ms · islands)" in text
