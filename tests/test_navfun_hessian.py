"""The analytic Hessian of V (eq. 3) against central differences of the analytic gradient,
on random workspaces."""

import numpy as np
import pytest

from nav import DipolarNavigationFunction, Obstacle, Workspace


def _random_field(rng: np.random.Generator) -> DipolarNavigationFunction:
    obstacles = tuple(
        Obstacle(tuple(rng.uniform(-80.0, 80.0, 3)), float(rng.uniform(3.0, 12.0)))
        for _ in range(rng.integers(0, 5))
    )
    return DipolarNavigationFunction(
        Workspace(150.0, 2.0, obstacles),
        tuple(rng.uniform(-20.0, 20.0, 3)),
        float(rng.uniform(-np.pi, np.pi)),
        k=float(rng.uniform(2.0, 6.0)),
        eps_nh=float(10.0 ** rng.uniform(-6.0, -2.0)),
    )


def _free_points(nf: DipolarNavigationFunction, rng: np.random.Generator, n: int) -> np.ndarray:
    """Points in free space, at least 1 unit from every obstacle surface, the boundary and
    the target (central differences need room)."""
    out = []
    while len(out) < n:
        p = rng.uniform(-120.0, 120.0, 3)
        ws = nf.workspace
        if np.linalg.norm(p) > ws.radius - ws.vehicle_radius - 1.0:
            continue
        if np.linalg.norm(p - np.asarray(nf.target_ned)) < 1.0:
            continue
        gaps = [np.linalg.norm(p - np.asarray(o.center_ned)) - o.radius - ws.vehicle_radius
                for o in ws.obstacles]  # fmt: skip
        if gaps and min(gaps) < 1.0:
            continue
        out.append(p)
    return np.array(out)


@pytest.mark.parametrize("seed", range(6))
def test_hessian_matches_central_differences_of_the_gradient(seed):
    rng = np.random.default_rng(seed)
    nf = _random_field(rng)
    points = _free_points(nf, rng, 20)
    hess = nf.hessian(points)
    h = 1e-5
    for p, analytic in zip(points, hess, strict=True):
        fd = np.column_stack([
            (nf.gradient(p + h * e)[0] - nf.gradient(p - h * e)[0]) / (2 * h) for e in np.eye(3)
        ])  # fmt: skip
        scale = max(np.abs(analytic).max(), 1e-300)
        assert np.abs(fd - analytic).max() <= 1e-5 * scale
        np.testing.assert_allclose(analytic, analytic.T, rtol=1e-9, atol=1e-12 * scale)


def test_hessian_is_zero_outside_free_space_and_at_the_target():
    nf = DipolarNavigationFunction(
        Workspace(100.0, 1.0, (Obstacle((30.0, 0.0, 0.0), 5.0),)), (0.0, 0.0, 0.0), 0.0, 4.0, 1e-6
    )
    hess = nf.hessian(np.array([[30.0, 1.0, 0.0], [0.0, 0.0, 0.0], [0.0, 120.0, 0.0]]))
    assert not hess.any()
