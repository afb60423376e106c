"""Homotopy classes: winding signatures and the best path of each class."""

import math

import numpy as np
import pytest

from island_aoa.pathplanning import (
    SCENES,
    NoPathError,
    Scene,
    homotopy_paths,
    path_collides,
    scene_clearance,
    shortest_path,
    winding_signature,
)

BOX = ((-9.0, 9.0), (-9.0, 9.0))


def two_discs():
    """Discs of radius 0.5 at (2, 0) and (5, 0) on the segment from (0, 0) to (7, 0)."""
    return Scene(start=(0, 0), goal=(7, 0), obstacles=[(2, 0, 0.5), (5, 0, 0.5)], bounds=BOX, name="two")


# Over (or under) both discs: tangent, arc, the outer bitangent y = +-0.5 of length 3, arc, tangent.
SAME_SIDE = 2 * math.sqrt(2**2 - 0.25) + 2 * 0.5 * (math.pi / 2 - math.acos(0.25)) + 3.0
# Over one and under the other: the inner bitangent (length sqrt(3^2 - 1^2)) between them.
CROSSING = (
    2 * math.sqrt(2**2 - 0.25) + math.sqrt(8.0) + 2 * 0.5 * (math.pi - math.acos(0.25) - math.acos(1 / 3))
)


def test_two_discs_have_four_classes_with_the_hand_computed_lengths():
    paths = homotopy_paths(two_discs(), max_classes=4)
    lengths = [p.length for p in paths]
    np.testing.assert_allclose(lengths, [SAME_SIDE, SAME_SIDE, CROSSING, CROSSING], rtol=1e-12)
    signatures = [p.signature for p in paths]
    assert len(set(signatures)) == 4
    # Same side twice: the signature entries agree; crossing: they differ.
    assert sorted(s[0] == s[1] for s in signatures) == [False, False, True, True]
    assert paths[0].length == shortest_path(two_discs()).length
    for p in paths:
        assert not path_collides(p.points, two_discs(), tol=1e-9)
        assert winding_signature(p.points, two_discs()) == p.signature


def test_max_classes_limits_and_orders_the_answer():
    sc = two_discs()
    assert len(homotopy_paths(sc, max_classes=1)) == 1
    two = homotopy_paths(sc, max_classes=2)
    assert [p.length for p in two] == pytest.approx([SAME_SIDE, SAME_SIDE], rel=1e-12)
    with pytest.raises(ValueError, match="max_classes must be an integer >= 1"):
        homotopy_paths(sc, max_classes=0)


def test_winding_signature_by_hand():
    sc = Scene(start=(0, 0), goal=(4, 0), obstacles=[(2, 0.5, 1)], bounds=BOX)
    assert winding_signature([(0, 0), (2, -1), (4, 0)], sc) == (0,)  # same side as the segment
    assert winding_signature([(0, 0), (2, 2), (4, 0)], sc) == (-1,)  # clockwise round the centre
    # Once more round the disc, anticlockwise, then on to the goal.
    loop = [(0, 0), (2, -1), (4, 0.5), (2, 2), (0, 0.5), (2, -1), (4, 0)]
    assert winding_signature(loop, sc) == (1,)


def test_paper_scenes_have_the_documented_competing_classes():
    # docs/pathplanning.md: paper4 7.6051, 7.6521, 7.6543, 8.4841; paper7 7.6275, 7.6521, 7.6562, 7.6668.
    for name, expected in {
        "paper4": [7.6051, 7.6521, 7.6543, 8.4841],
        "paper7": [7.6275, 7.6521, 7.6562, 7.6668],
    }.items():
        paths = homotopy_paths(SCENES[name], max_classes=4)
        assert [round(p.length, 4) for p in paths][: len(expected)] == expected, name
        assert len({p.signature for p in paths}) == len(paths)


def test_classes_with_a_robot_radius_and_a_polygon():
    sc = Scene(
        start=(0, 0),
        goal=(7, 0),
        obstacles=[(5, 0, 0.5)],
        polygons=[[(1.5, -0.5), (2.5, -0.5), (2.5, 0.5), (1.5, 0.5)]],
        bounds=BOX,
    )
    paths = homotopy_paths(sc, robot_radius=0.1)
    assert len(paths) == 4 and len({p.signature for p in paths}) == 4
    assert all(scene_clearance(p.points, sc) >= 0.1 - 1e-9 for p in paths)
    assert [p.length for p in paths] == sorted(p.length for p in paths)


def test_no_obstacles_and_start_equals_goal():
    empty = Scene(start=(0, 0), goal=(3, 4), obstacles=[], bounds=BOX)
    (only,) = homotopy_paths(empty)
    assert only.length == 5.0 and only.signature == ()
    same = Scene(start=(1, 1), goal=(1, 1), obstacles=[(3, 3, 1)], bounds=BOX)
    (zero,) = homotopy_paths(same)
    assert zero.length == 0.0 and zero.points.tolist() == [[1.0, 1.0]]


def test_no_path_is_an_error():
    ring = [(3 + 1.5 * math.cos(a), 1.5 * math.sin(a), 0.5) for a in np.linspace(0, 2 * math.pi, 13)[:-1]]
    sc = Scene(start=(-3, 0), goal=(3, 0), obstacles=ring, bounds=BOX)
    with pytest.raises(NoPathError):
        homotopy_paths(sc)
