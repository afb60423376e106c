"""The polish's analytic gradient of the path cost agrees with central differences."""

import numpy as np
import pytest

from island_aoa.pathplanning import SCENES, PathCost, Scene
from island_aoa.pathplanning.gradient import value_and_gradient
from reproduction.scenes import family_scenes


def _scenes():
    families = family_scenes(13, 1)
    overlapping = Scene(
        start=(0, 0),
        goal=(6, 0),
        obstacles=[(2.0, 0.2, 0.8), (2.6, -0.2, 0.6)],
        polygons=[[(3.8, -0.6), (4.8, -0.4), (4.3, 0.7)], [(4.2, -0.2), (5.0, 0.0), (4.6, 0.9)]],
        bounds=((-1, 7), (-3, 3)),
    )
    return [SCENES["paper4"], overlapping, *(group[0] for group in families.values())]


@pytest.mark.parametrize("radius", [0.0, 0.2])
def test_the_gradient_matches_central_differences(radius):
    rng = np.random.default_rng(int(radius * 10))
    for scene in _scenes():
        cost = PathCost(scene, waypoints=5, robot_radius=radius, infeasible_factor=1.0)
        for _ in range(6):
            z = rng.uniform(-0.1, 1.1, cost.dim)  # some paths leave the workspace or slow down
            value, gradient = value_and_gradient(cost, z)
            assert value == pytest.approx(cost(z[None])[0], rel=1e-13)
            h = 1e-6
            step = h * np.eye(cost.dim)
            central = (cost(z + step) - cost(z - step)) / (2 * h)
            np.testing.assert_allclose(gradient, central, rtol=1e-5, atol=1e-6 * np.abs(central).max())


def test_a_curvature_limit_is_refused():
    cost = PathCost(SCENES["paper4"], max_curvature=2.0)
    with pytest.raises(ValueError, match="curvature limit"):
        value_and_gradient(cost, np.full(cost.dim, 0.5))
