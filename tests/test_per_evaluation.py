"""The per-evaluation table and the loop's cost: the scripts run, and the committed block is their data's rendering."""

import json
from pathlib import Path

import pytest

from reproduction import loop_cost, per_evaluation

ROOT = Path(__file__).resolve().parent.parent


def test_the_loop_cost_splits_a_run_into_its_steps_and_its_loop():
    result = loop_cost.measure("apaoa", maxiter=20, rounds=1)
    (row,) = result["rounds"]
    assert row["total"] == pytest.approx(row["steps"] + row["loop"])
    assert 0 < row["loop"] < row["total"] and result["ratio"]["median"] > 1
    assert set(result["parts_median"]) == {label for label, _, _ in loop_cost.LOOP_PARTS}
    assert "full / steps" in loop_cost.format_report(result)


def test_targets_follow_the_written_rule():
    data = {
        "per_eval": {
            "pygmo sade, scalar Python function": [2.0, 3.0],
            "island_aoa APAOA, scalar Python function": [
                1.5,
                3.5,
            ],  # medians 2.5 / 2.5: met only if bests pass
            "island_aoa APAOA, vectorised Problem (F1)": [1.0, 1.2],
        },
        "loop": {"ratio": {"median": 1.25, "min": 1.1, "max": 1.3}},
    }
    verdicts = [t[3] for t in per_evaluation.targets(data)]
    assert verdicts == ["met", "met", "not shown on this host"]
    data["per_eval"]["island_aoa APAOA, scalar Python function"] = [2.0, 3.5]  # median fails, best passes
    assert per_evaluation.targets(data)[0][3] == "not shown on this host"
    data["per_eval"]["island_aoa APAOA, scalar Python function"] = [3.5, 4.0]
    assert per_evaluation.targets(data)[0][3] == "not met"


@pytest.mark.slow
def test_the_quick_run_writes_its_json_and_block(tmp_path):
    (tmp_path / "performance.md").write_text(
        "a\n<!-- per-evaluation:begin -->\nold\n<!-- per-evaluation:end -->\nb\n"
    )
    assert per_evaluation.main(["--quick", "--out", str(tmp_path)]) == 0
    data = json.loads((tmp_path / "performance-peers.json").read_text())
    assert (
        data["settings"]["iterations"] == 50
        and "island_aoa APAOA, scalar Python function" in data["per_eval"]
    )
    page = (tmp_path / "performance.md").read_text()
    assert "| island_aoa APAOA, scalar Python function |" in page and "old" not in page


def test_the_committed_block_is_the_rendering_of_the_committed_json():
    data = json.loads((ROOT / "docs" / "performance-peers.json").read_text())
    block = per_evaluation.render(data, "python -m reproduction.per_evaluation --write")
    assert block in (ROOT / "docs" / "performance.md").read_text()


def test_pyswarms_writes_no_log_file_and_leaves_logging_alone(tmp_path, monkeypatch):
    import importlib.util
    import logging

    if importlib.util.find_spec("pyswarms") is None:  # not imported here: importing it is what is tested
        pytest.skip("pyswarms is not installed")

    monkeypatch.chdir(tmp_path)
    root = logging.getLogger()
    before = (root.level, list(root.handlers))
    assert per_evaluation._pyswarms(5, 0) == 5 * per_evaluation.POP
    assert (root.level, list(root.handlers)) == before
    assert list(tmp_path.iterdir()) == []
