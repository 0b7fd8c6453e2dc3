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
        reach=float(rng.uniform(2.0, 40.0)) if rng.random() < 0.5 else None,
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


def _near(rng: np.random.Generator, centre, radius: float, n: int, side: float = 1.0):
    """``n`` points at ``radius + side * 10^U(-8, 1)`` from ``centre`` (outside a sphere of
    ``radius`` for ``side = 1``, inside for -1)."""
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    return np.asarray(centre) + u * (radius + side * 10.0 ** rng.uniform(-8.0, 1.0, (n, 1)))


@pytest.mark.parametrize("seed", range(6))
def test_scalar_path_agrees_with_the_vectorised(seed):
    """``scalar_hessian`` (plain floats, one point) against ``value``/``gradient``/``hessian``
    on an (N, 3) array: uniform points, points 1e-8..10 units from each obstacle's surface
    and the boundary (both sides) and from the target.

    V and grad V agree to 1e-12 of the point's largest entry, the Hessian to 1e-12 plus
    1e-14 over the distance to the nearest surface or the target. Not bit-identical on an
    array: numpy's (N, 3) @ (3,) (x = J_Id^T d) runs through BLAS with fused multiply-adds,
    its one-row call and the scalar path do not; one ulp of x (or of anything else) moves the
    Hessian by ~ulp / gap near a surface, where its 1/g^2 terms cancel (measured: 1.6e-8 at
    a gap of 1e-8, 5e-12 at 1e-4, 1.5e-13 beyond 1e-2). On one point (a (1, 3) array, the
    old per-call path of nav.fixedwing) the two agree bit for bit on this machine."""
    rng = np.random.default_rng(100 + seed)
    nf = _random_field(rng)
    ws = nf.workspace
    world = np.sqrt(ws.radius**2 - ws.vehicle_radius**2)  # beta_0 = 0 there
    points = np.vstack([
        rng.uniform(-150.0, 150.0, (300, 3)),
        *(_near(rng, o.center_ned, o.radius + ws.vehicle_radius, 60) for o in ws.obstacles),
        *(_near(rng, o.center_ned, o.radius + ws.vehicle_radius, 10, -1.0)
          for o in ws.obstacles),
        _near(rng, nf.target_ned, 0.0, 60),
        _near(rng, (0.0, 0.0, 0.0), world, 60, -1.0),
        _near(rng, (0.0, 0.0, 0.0), world, 10),
    ])  # fmt: skip
    f = nf.scalar_hessian()
    scalar = np.array([f(*p) for p in points])
    hess = nf.hessian(points).reshape(-1, 9)[:, [0, 1, 2, 4, 5, 8]]
    vectorised = np.column_stack([nf.value(points), nf.gradient(points), hess])
    assert np.array_equal(hess, nf.hessian(points).reshape(-1, 9)[:, [0, 3, 6, 4, 7, 8]])
    obstacles = ws.clearances(points)[0]
    boundary = world - np.linalg.norm(points, axis=1)
    to_target = np.linalg.norm(points - np.asarray(nf.target_ned), axis=1)
    gap = np.minimum.reduce([boundary, obstacles.min(axis=1, initial=np.inf), to_target])
    # (the clearances are differences of distances, the field's of squares: within 1e-9 of
    # a surface the two may disagree about the side)
    outside = (boundary < -1e-9) | (obstacles < -1e-9).any(axis=1)
    assert outside.sum() >= 10 and np.all(scalar[outside] == [1.0, *[0.0] * 9])
    free = (gap > 1e-9) & (obstacles > 1e-9).all(axis=1)
    assert free.sum() >= 200
    for part, (lo, hi) in {"V": (0, 1), "grad V": (1, 4), "Hessian": (4, 10)}.items():
        ref, got = vectorised[free, lo:hi], scalar[free, lo:hi]
        scale = np.abs(ref).max(axis=1)
        rtol = 1e-12 + (1e-14 / gap[free] if part == "Hessian" else 0.0)
        err = np.abs(got - ref).max(axis=1)
        assert np.all(err <= rtol * scale), (part, float(np.max(err / scale / rtol)))
    assert f(*nf.target_ned) == (0.0,) * 10  # at the target, as hessian() and gradient()
