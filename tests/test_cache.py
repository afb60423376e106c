"""The run cache recomputes what it cannot use, and says which file; its logs skip bad lines."""

import json
import pickle
from pathlib import Path

import pytest

from reproduction import tables
from reproduction.cache import CACHE_FORMAT, CacheWarning, Cell, CellCache, append_jsonl, read_jsonl
from reproduction.parallel import run_cells

CELL = Cell("island_aoa", "AOA", "F1", 3, seed=7, pop_size=6, maxiter=4, options=(("method", "aoa"),))
GOOD = {"fun": 0.25, "nfev": 30, "history": [1.0, 0.5, 0.25, 0.25], "seconds": 0.01, "cpu_seconds": 0.01}


def stored(result=GOOD, **top):
    return {"format": CACHE_FORMAT, "cell": CELL.as_dict(), "result": result, **top}


def text(obj):
    return json.dumps(obj, allow_nan=True).encode()


class Touch:
    """Unpickling this creates a file: the cache must never do it."""

    def __init__(self, path):
        self.path = path

    def __reduce__(self):
        return (Path.touch, (self.path,))


MALFORMED = {
    "a JSON list": (text([1, 2]), "holds a JSON list, not an object"),
    "a JSON string": (text("result"), "holds a JSON str, not an object"),
    "JSON null": (b"null", "holds a JSON NoneType, not an object"),
    "no result": (text({"format": CACHE_FORMAT, "cell": CELL.as_dict()}), "has no 'result'"),
    "a result that is a list": (text(stored([0.25])), "the result is a list, not an object"),
    "a string fun": (text(stored({**GOOD, "fun": "0.25"})), "'fun' is '0.25', not a number"),
    "a NaN fun": (text(stored({**GOOD, "fun": float("nan")})), "'fun' is NaN"),
    "a boolean fun": (text(stored({**GOOD, "fun": True})), "'fun' is True, not a number"),
    "no nfev": (text(stored({k: v for k, v in GOOD.items() if k != "nfev"})), "has no 'nfev'"),
    "a negative nfev": (text(stored({**GOOD, "nfev": -1})), "'nfev' is -1, not an integer >= 0"),
    "a fractional nfev": (text(stored({**GOOD, "nfev": 2.5})), "'nfev' is 2.5"),
    "a string in the history": (text(stored({**GOOD, "history": [1.0, "x"]})), "'history' is not a list"),
    "a NaN time": (text(stored({**GOOD, "seconds": float("nan")})), "'seconds' is nan"),
    "an infinite x": (text(stored({**GOOD, "x": [float("inf")]})), "'x' is not a list of finite"),
    "bad UTF-8": (text(stored())[:-20] + b"\xff\xfe" + text(stored())[-20:], "is not UTF-8 text"),
    "a truncated file": (text(stored())[:-7], "is not valid JSON"),
    "an empty file": (b"", "is not valid JSON"),
    "another cell": (text({**stored(), "cell": {**CELL.as_dict(), "seed": 8}}), "holds another cell"),
}


@pytest.mark.parametrize("kind", sorted(MALFORMED))
def test_a_malformed_cell_file_is_named_in_a_warning_and_treated_as_missing(kind, tmp_path):
    raw, problem = MALFORMED[kind]
    cache = CellCache(tmp_path)
    path = cache.path(CELL)
    path.parent.mkdir(parents=True)
    path.write_bytes(raw)
    with pytest.warns(CacheWarning) as caught:
        assert cache.get(CELL) is None
    message = str(caught[0].message)
    assert message.startswith(f"{path}: ") and problem in message, message
    assert "computed again" in message
    with pytest.warns(CacheWarning):
        assert cache.missing([CELL]) == [CELL]


def test_a_malformed_cell_is_recomputed_and_its_file_replaced(tmp_path):
    cache = CellCache(tmp_path)
    path = cache.path(CELL)
    path.parent.mkdir(parents=True)
    path.write_bytes(text(stored({**GOOD, "fun": "oops"})))
    with pytest.warns(CacheWarning, match="'fun' is 'oops'"):
        report = run_cells([CELL], cache, processes=1, progress=False)
    assert (report.from_cache, report.computed) == (0, 1)
    fresh = cache.get(CELL)  # no warning now: the file was rewritten
    assert isinstance(fresh["fun"], float) and fresh["nfev"] == 6 * 5
    assert json.loads(path.read_text())["result"] == fresh


def test_the_value_a_good_file_holds_is_returned_without_a_warning(tmp_path, recwarn):
    cache = CellCache(tmp_path)
    cache.put(CELL, GOOD)
    assert cache.get(CELL) == GOOD
    nan_history = {**GOOD, "history": [float("nan"), 0.5]}  # NaN before a run's first value is allowed
    cache.put(CELL, nan_history)
    assert cache.get(CELL)["history"][1] == 0.5
    assert not [w for w in recwarn if issubclass(w.category, CacheWarning)]


def test_a_file_of_an_older_format_is_ignored_quietly(tmp_path, recwarn):
    cache = CellCache(tmp_path)
    path = cache.path(CELL)
    path.parent.mkdir(parents=True)
    path.write_bytes(text(stored(format=CACHE_FORMAT - 1)))
    assert cache.get(CELL) is None
    assert not [w for w in recwarn if issubclass(w.category, CacheWarning)]


def test_an_unreadable_cell_file_is_named(tmp_path):
    cache = CellCache(tmp_path)
    cache.path(CELL).mkdir(parents=True)  # a directory where the file should be
    with pytest.warns(CacheWarning, match="cannot be read"):
        assert cache.get(CELL) is None


def test_a_pickle_in_the_cache_is_never_unpickled(tmp_path):
    marker = tmp_path / "unpickled"
    cache = CellCache(tmp_path)
    path = cache.path(CELL)
    path.parent.mkdir(parents=True)
    path.write_bytes(pickle.dumps(Touch(marker)))
    with pytest.warns(CacheWarning, match="not UTF-8 text|not valid JSON"):
        assert cache.get(CELL) is None
    assert not marker.exists()


def test_a_malformed_result_is_refused_before_it_is_stored(tmp_path):
    cache = CellCache(tmp_path)
    with pytest.raises(ValueError, match="cannot be stored: 'fun' is NaN"):
        cache.put(CELL, {**GOOD, "fun": float("nan")})
    assert not cache.path(CELL).exists()


def test_a_partial_line_in_a_log_is_skipped_with_a_warning(tmp_path):
    log = tmp_path / "invocations-quick.jsonl"
    append_jsonl(log, {"started": "a", "computed": 3})
    append_jsonl(log, {"started": "b", "computed": 4})
    with open(log, "a") as fh:
        fh.write('{"started": "c", "comp')  # the write an interrupted run left
    with pytest.warns(CacheWarning, match=r"invocations-quick.jsonl: line 3 is not valid JSON"):
        assert [r["started"] for r in read_jsonl(log)] == ["a", "b"]
    # the next record starts a line of its own, and is read back
    append_jsonl(log, {"started": "d", "computed": 5})
    with pytest.warns(CacheWarning, match="line 3"):
        assert [r["started"] for r in tables._read_jsonl(str(log))] == ["a", "b", "d"]


def test_log_lines_that_are_not_objects_or_not_utf8_are_skipped(tmp_path):
    log = tmp_path / "log.jsonl"
    log.write_bytes(b'{"a": 1}\n[1, 2]\n\n"x"\n{"b": \xff}\n{"c": 3}\n')
    with pytest.warns(CacheWarning) as caught:
        assert read_jsonl(log) == [{"a": 1}, {"c": 3}]
    messages = [str(w.message) for w in caught]
    assert any("line 2 is a JSON list, not an object" in m for m in messages)
    assert any("line 4 is a JSON str" in m for m in messages)
    assert any("line 5 is not UTF-8 text" in m for m in messages)
    assert read_jsonl(tmp_path / "none.jsonl") == []
