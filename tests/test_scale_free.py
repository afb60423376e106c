"""Scale-free geometry: a scene and its copy scaled or moved by any factor plan and solve the same."""

import numpy as np
import pytest

from island_aoa.pathplanning import SCENES, Scene, SceneError, plan, shortest_path
from island_aoa.pathplanning.scene import normalised, unit_frame
from reproduction.scenes import family_scene


def scaled(scene, factor, shift=(0.0, 0.0)):
    shift = np.asarray(shift, dtype=float)
    obstacles = np.asarray(scene.obstacles, dtype=float).reshape(-1, 3)
    return Scene(
        start=scene.start * factor + shift,
        goal=scene.goal * factor + shift,
        obstacles=np.column_stack([obstacles[:, :2] * factor + shift, obstacles[:, 2] * factor]),
        bounds=np.asarray(scene.bounds) * factor + shift[:, None],
        polygons=[np.asarray(p) * factor + shift for p in scene.polygons],
        name=scene.name,
    )


@pytest.mark.parametrize("factor", [1e-12, 1e-9, 1e9, 1e150])
def test_the_exact_optimum_scales_with_the_scene(factor):
    scene = family_scene("mixed", 4)
    reference = shortest_path(scene, robot_radius=0.2).length
    path = shortest_path(scaled(scene, factor), robot_radius=0.2 * factor)
    assert path.length / factor == pytest.approx(reference, rel=1e-9)
    np.testing.assert_allclose(path.points[[0, -1]] / factor, [scene.start, scene.goal], rtol=1e-12)


def test_plan_gives_the_same_ratio_from_1e_minus_9_to_1e9():
    scene = family_scene("narrow", 2)
    ratios = []
    for factor in (1e-9, 1.0, 1e9):
        res = plan(
            scaled(scene, factor, shift=(3.0 * factor, -7.0 * factor)), seed=0, robot_radius=0.2 * factor
        )
        assert res.success and res.min_clearance >= 0.2 * factor
        np.testing.assert_array_equal(res.points[[0, -1]], [res.scene.start, res.scene.goal])
        ratios.append(res.ratio)
    assert max(ratios) - min(ratios) <= 1e-6


def test_coordinates_near_1e154_plan():
    res = plan(scaled(SCENES["yarpiz3"], 1e154), seed=0, refine=False)
    assert res.success and 1.0 <= res.ratio < 1.01


def test_a_workspace_whose_span_is_not_finite_is_refused():
    with pytest.raises(SceneError, match=r"bounds.*span.*must be a finite number"):
        Scene(start=(0, 0), goal=(1, 1), obstacles=[(0.5, 0.5, 0.1)], bounds=((-1e308, 1e308), (-1, 2)))


def test_the_unit_frame_centres_the_workspace_and_scales_its_larger_side_to_one():
    scene = scaled(SCENES["paper4"], 1e-6, shift=(5.0, 5.0))
    frame = unit_frame(scene)
    unit, _ = normalised(scene)
    np.testing.assert_allclose(unit.bounds, [[-0.5, 0.5], [-0.5, 0.5]])
    np.testing.assert_allclose(frame.from_unit(frame.to_unit(scene.start)), scene.start)
    a, _ = normalised(scaled(SCENES["paper4"], 1e-9), quantum=2.0**-40)
    b, _ = normalised(scaled(SCENES["paper4"], 1e9), quantum=2.0**-40)
    np.testing.assert_array_equal(a.obstacles, b.obstacles)
