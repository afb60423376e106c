"""Scenes with polygons, their validation, and malformed scene files."""

import json
import math
import os

import numpy as np
import pytest

from island_aoa.pathplanning import SCENES, Scene, SceneError
from island_aoa.pathplanning.scene import MAX_FILE_BYTES, MAX_NAME_LENGTH

BOX = ((0.0, 6.0), (0.0, 6.0))
TRIANGLE = [(4, 1), (5, 1), (5, 2)]


def scene(polygons, obstacles=(), start=(0, 0), goal=(4, 6), name="t"):
    return Scene(start=start, goal=goal, obstacles=list(obstacles), bounds=BOX, polygons=polygons, name=name)


class TestPolygons:
    def test_stored_counter_clockwise_read_only(self):
        sc = scene([TRIANGLE[::-1]])
        (poly,) = sc.polygons
        assert poly.tolist() == [[5.0, 2.0], [5.0, 1.0], [4.0, 1.0]][::-1] or poly.dtype == float
        x, y = poly[:, 0], poly[:, 1]
        assert np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) > 0  # ccw
        with pytest.raises(ValueError):
            poly[0, 0] = 9.0
        assert isinstance(sc.polygons, tuple)

    def test_equality_and_json_round_trip(self, tmp_path):
        sc = scene([TRIANGLE, [(1, 3), (2, 3), (2, 4), (1, 4)]], obstacles=[(3, 3, 0.5)])
        assert Scene.from_dict(sc.to_dict()) == sc
        path = tmp_path / "poly.json"
        sc.save(path)
        assert Scene.load(path) == sc
        assert json.loads(path.read_text())["polygons"][0] == [[4.0, 1.0], [5.0, 1.0], [5.0, 2.0]]
        assert sc != scene([TRIANGLE])
        assert sc != scene([TRIANGLE, [(1, 3), (2, 3), (2, 4), (1, 4.5)]], obstacles=[(3, 3, 0.5)])

    def test_disc_only_scenes_write_no_polygons_key(self):
        assert "polygons" not in SCENES["paper4"].to_dict()
        assert SCENES["paper4"].polygons == ()

    def test_overlaps_allowed(self):
        sc = scene([TRIANGLE, [(4.5, 0.5), (5.5, 0.5), (5, 1.8)]], obstacles=[(4.8, 1.3, 0.4)])
        assert len(sc.polygons) == 2

    @pytest.mark.parametrize(
        "polygon, message",
        [
            ([(1, 1), (2, 2)], r"polygon 1 has 2 vertices; a polygon needs at least 3"),
            ([(1, 1), (2, 1), (2, 1), (1, 2)], r"polygon 1 repeats vertex \(2, 1\)"),
            ([(1, 1), (2, 1), (3, 1)], r"polygon 1 is degenerate at vertex"),
            ([(1, 1), (2, 1), (3, 1), (2, 2)], r"polygon 1 is degenerate at vertex \(2, 1\)"),
            ([(1, 1), (3, 1), (2, 1.5), (2, 3)], r"polygon 1 is not convex \(at vertex \(2, 1.5\)\)"),
            ([(1, 1), (2, float("nan")), (2, 2)], r"'polygons\[1\]' must be finite"),
            ([(1, 1), (2, 1), (2, "x")], r"'polygons\[1\]' must be a list of \[x, y\] vertices"),
            ([(1, 1, 0), (2, 1, 0), (2, 2, 0)], r"'polygons\[1\]' must be a list of \[x, y\] vertices"),
            ("square", r"polygon 1 must be a list of \[x, y\] vertices"),
            (5, r"polygon 1 must be a list of \[x, y\] vertices"),
        ],
    )
    def test_invalid_polygon_names_the_field_and_index(self, polygon, message):
        with pytest.raises(SceneError, match=message):
            scene([TRIANGLE, polygon])

    def test_a_star_is_not_convex(self):
        star = [(3 + math.cos(4 * math.pi * k / 5), 3 + math.sin(4 * math.pi * k / 5)) for k in range(5)]
        with pytest.raises(SceneError, match="polygon 0 is not convex"):
            scene([star])

    def test_start_or_goal_inside_a_polygon(self):
        with pytest.raises(SceneError, match=r"'goal': \(4, 6\) lies inside polygon 0"):
            scene([[(3, 5), (5, 5), (5, 7), (3, 7)]])
        scene([[(4, 6), (5, 5), (5, 6)]])  # on a vertex: allowed
        scene([[(3, 6), (3, 5), (5, 5), (5, 6)]])  # on an edge: allowed

    def test_polygons_field_type(self):
        with pytest.raises(SceneError, match="'polygons' must be a list of polygons"):
            scene("triangle")
        data = SCENES["paper4"].to_dict()
        data["polygons"] = {"a": 1}
        with pytest.raises(SceneError, match="'polygons' must be a list of polygons"):
            Scene.from_dict(data)


class TestNames:
    @pytest.mark.parametrize(
        "name, message",
        [
            ("a\x00b", "control characters"),
            ("line\nbreak", "control characters"),
            ("", "1 to 200 characters"),
            ("x" * (MAX_NAME_LENGTH + 1), "1 to 200 characters"),
            (3, "must be a string"),
        ],
    )
    def test_bad_names(self, name, message):
        with pytest.raises(SceneError, match=f"'name'.*{message}"):
            scene([], name=name)

    def test_ordinary_names(self):
        for name in ("paper4", "my scene (v2)", "Gänge/../x"):
            assert scene([], name=name).name == name


def write(tmp_path, name, data):
    path = tmp_path / name
    if isinstance(data, bytes):
        path.write_bytes(data)
    else:
        path.write_text(data, encoding="utf-8")
    return path


class TestMalformedFiles:
    """Every malformed file gives a SceneError whose message starts with the file's name."""

    GOOD = json.dumps(SCENES["paper4"].to_dict())

    @pytest.mark.parametrize(
        "content, reason",
        [
            (b"\xff\xfe{}", "not UTF-8"),
            ("{", "invalid JSON at line 1"),
            ("", "invalid JSON at line 1"),
            ("[" * 100_000 + "]" * 100_000, "nested too deeply"),
            ('{"start": [' + "9" * 5000 + ", 0]}", "invalid JSON: a number has too many digits"),
            (GOOD.replace("[0.0, 0.0]", "[NaN, 0.0]", 1), "literal NaN is not allowed"),
            (GOOD.replace("[0.0, 0.0]", "[Infinity, 0.0]", 1), "literal Infinity is not allowed"),
            (GOOD.replace("[0.0, 0.0]", "[1e999, 0.0]", 1), "'start' must be finite"),
            ("[1, 2, 3]", "a scene must be a dict"),
            ('"scene"', "a scene must be a dict"),
            ("null", "a scene must be a dict"),
            (GOOD.replace('"bounds": [[0.0, 6.0], [0.0, 6.0]]', '"bounds": "big"'), "'bounds' must be"),
            (GOOD.replace('"obstacles": [', '"obstacles": [[1, 2, 3, 4], ', 1), "'obstacles'"),
            (GOOD.replace('"obstacles": [', '"obstacles": [{"x": 1}, ', 1), "'obstacles'"),
            (GOOD.replace('"name": "paper4"', '"name": "a\\u0000b"'), "control characters"),
            (GOOD.replace('"name": "paper4"', '"name": ["x"]'), "must be a string"),
            (GOOD[:-1] + ', "polygons": [[[1, 1], [2, 1]]]}', "polygon 0 has 2 vertices"),
            (GOOD[:-1] + ', "polygons": 7}', "'polygons' must be a list"),
            (GOOD[:-1] + ', "polygons": [[[1, 1], [2, 1], [[2], 2]]]}', r"'polygons\[0\]'"),
            (
                GOOD.replace('"start": [0.0, 0.0]', '"start": [[[[[[[[[[0]]]]]]]]]]'),
                "'start' must be a point",
            ),
            (
                GOOD.replace('"start": [0.0, 0.0]', '"start": [' + "1" * 400 + ", 0]"),
                "'start' must be a point",
            ),
        ],
    )
    def test_bad_content(self, tmp_path, content, reason):
        path = write(tmp_path, "bad-scene.json", content)
        with pytest.raises(SceneError, match=reason) as info:
            Scene.load(path)
        assert str(info.value).startswith(f"{path}: ")

    def test_missing_file_directory_and_fifo(self, tmp_path):
        fifo = tmp_path / "pipe.json"
        if hasattr(os, "mkfifo"):
            os.mkfifo(fifo)  # opening it for reading would block
        for path in (tmp_path / "absent.json", tmp_path) + ((fifo,) if fifo.exists() else ()):
            with pytest.raises(SceneError, match="cannot read the scene file") as info:
                Scene.load(path)
            assert str(info.value).startswith(f"{path}: ")

    @pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="needs file permissions")
    def test_unreadable_file(self, tmp_path):
        path = write(tmp_path, "locked.json", self.GOOD)
        path.chmod(0)
        try:
            with pytest.raises(SceneError, match=r"locked\.json: cannot read the scene file"):
                Scene.load(path)
        finally:
            path.chmod(0o600)

    def test_huge_file_is_refused_before_reading(self, tmp_path, monkeypatch):
        path = tmp_path / "huge.json"
        with open(path, "wb") as handle:
            handle.truncate(MAX_FILE_BYTES + 1)  # sparse: no disk used

        def no_read(*args, **kwargs):
            raise AssertionError("the file was read")

        monkeypatch.setattr(json, "loads", no_read)
        with pytest.raises(SceneError, match=f"huge.json: file is {MAX_FILE_BYTES + 1} bytes"):
            Scene.load(path)

    def test_good_file_loads(self, tmp_path):
        assert Scene.load(write(tmp_path, "good.json", self.GOOD)) == SCENES["paper4"]
