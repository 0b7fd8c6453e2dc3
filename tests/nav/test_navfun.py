"""The dipolar navigation function, eq. (3): closed forms, invariants, numerics."""

import dataclasses
import math
from decimal import Decimal, localcontext

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import nav


def _nf(obstacles=(), k=4.0, eps=1e-3, target=(0.0, 0.0, 0.0), azimuth=0.0, radius=150.0,
        reach=None):  # fmt: skip
    ws = nav.Workspace(radius, 2.0, tuple(nav.Obstacle(c, r) for c, r in obstacles))
    return nav.DipolarNavigationFunction(ws, target, azimuth, k, eps, reach)


def test_closed_form_without_obstacles():
    nf = _nf(k=2.0, eps=0.5)
    p = np.array([[3.0, 4.0, 12.0]])
    gamma = 169.0
    h = 0.5 + 9.0
    beta = 150.0**2 - 169.0 - 4.0
    expected = gamma / (gamma**2 + h * beta) ** 0.5  # eq. (3) as printed, k = 2
    assert nf.value(p)[0] == pytest.approx(expected, rel=1e-14)


def test_target_azimuth_rotates_the_dipole():
    # with azimuth 90 deg the target axis is East: H uses the y coordinate
    east = _nf(azimuth=math.pi / 2, k=2.0, eps=0.5)
    north = _nf(azimuth=0.0, k=2.0, eps=0.5)
    assert east.value([[0.0, 3.0, 4.0]])[0] == pytest.approx(north.value([[3.0, 0.0, 4.0]])[0])
    assert east.along_target([[1.0, 2.0, 3.0]])[0] == pytest.approx(2.0)


def test_zero_at_target_and_one_on_surfaces():
    nf = _nf([((-50.0, 0.0, 0.0), 10.0)])
    assert nf.value([[0.0, 0.0, 0.0]])[0] == 0.0
    assert np.all(nf.gradient([[0.0, 0.0, 0.0]]) == 0.0)
    # just outside the obstacle (surface at |p - c| = r + r_i = 12) and the boundary
    near_obstacle = [[-50.0 + 12.0 + 1e-9, 0.0, 0.0]]
    near_boundary = [[0.0, math.sqrt(150.0**2 - 4.0) - 1e-9, 0.0]]
    assert nf.value(near_obstacle)[0] > 1 - 1e-6
    assert nf.value(near_boundary)[0] > 1 - 1e-6
    # inside: defined as 1 with zero gradient
    assert nf.value([[-50.0, 0.0, 0.0]])[0] == 1.0
    assert np.all(nf.gradient([[-50.0, 0.0, 0.0]]) == 0.0)


def printed_log_v(nf: nav.DipolarNavigationFunction, point, digits: int = 60) -> float:
    """log V of eq. (3) *as printed*, ``log(gamma_d / (gamma_d^k + H G beta_0)^(1/k))``,
    evaluated in ``digits``-digit decimal arithmetic: no log-space rewriting, no overflow
    (decimal exponents are unbounded here), an independent reference for the float code.
    With a ``reach`` D (one for all obstacles or one per obstacle, ``None`` for the paper's
    term), each g_i is ``g_i g_0i / (g_i + g_0i)``, ``g_0i = D (2 (r + r_i) + D)``."""
    with localcontext() as ctx:
        ctx.prec = digits
        ctx.Emax, ctx.Emin = 10**9, -(10**9)
        p = [Decimal(float(c)) for c in point]
        t = [Decimal(float(c)) for c in nf.target_ned]
        d = [a - b for a, b in zip(p, t, strict=True)]
        gamma = sum(c * c for c in d)
        x = d[0] * Decimal(math.cos(nf.target_azimuth)) + d[1] * Decimal(
            math.sin(nf.target_azimuth)
        )
        h = Decimal(nf.eps_nh) + x * x
        r = Decimal(nf.workspace.vehicle_radius)
        beta = Decimal(nf.workspace.radius) ** 2 - sum(c * c for c in p) - r * r
        g = Decimal(1)
        for i, ob in enumerate(nf.workspace.obstacles):
            e = [a - Decimal(float(c)) for a, c in zip(p, ob.center_ned, strict=True)]
            g_i = sum(c * c for c in e) - (r + Decimal(ob.radius)) ** 2
            reach = nf.reach[i] if isinstance(nf.reach, tuple) else nf.reach
            if reach is not None:
                reach = Decimal(reach)
                g0 = reach * (2 * (r + Decimal(ob.radius)) + reach)
                g_i = g_i * g0 / (g_i + g0)
            g *= g_i
        k = Decimal(nf.k)
        v = gamma / (gamma**k + h * g * beta) ** (1 / k)
        return float(v.ln())


def _random_free_points(nf: nav.DipolarNavigationFunction, rng, n: int) -> np.ndarray:
    p = rng.uniform(-nf.workspace.radius, nf.workspace.radius, size=(4 * n, 3))
    obstacles, boundary = nf.workspace.clearances(p)
    ok = (boundary > 1.0) & np.all(obstacles > 1.0, axis=1)
    return p[ok][:n]


workspaces = st.builds(
    lambda seed, m, k, eps, reach: (seed, m, k, eps, reach),
    st.integers(0, 2**31),
    st.integers(0, 8),
    st.floats(1.0, 12.0),
    st.sampled_from([1e-6, 1e-3, 1e-1]),
    st.none() | st.floats(1.0, 60.0),  # a bounded reach (examples/bounded_reach.py's field)
)


def _random_nf(seed, m, k, eps, reach):
    rng = np.random.default_rng(seed)
    obstacles = []
    while len(obstacles) < m:
        c = rng.uniform(-100, 100, 3)
        r = rng.uniform(3, 15)
        if (
            np.linalg.norm(c) + r < 140
            and np.linalg.norm(c) > r + 5
            and all(np.linalg.norm(c - np.asarray(o)) > r + ro for o, ro in obstacles)
        ):
            obstacles.append((tuple(c), r))
    azimuth = rng.uniform(-math.pi, math.pi)
    return _nf(obstacles, k=k, eps=eps, azimuth=azimuth, reach=reach), rng


@settings(max_examples=40)
@given(workspaces)
def test_gradient_matches_central_differences(params):
    """Analytic grad V / V vs central differences of log V (1e-5 relative)."""
    nf, rng = _random_nf(*params)
    p = _random_free_points(nf, rng, 20)
    grad = nf.gradient(p) / nf.value(p)[:, None]  # grad log V
    h = 1e-5
    fd = np.empty_like(p)
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        fd[:, j] = (nf.log_value(p + e) - nf.log_value(p - e)) / (2 * h)
    err = np.linalg.norm(grad - fd, axis=1) / np.maximum(np.linalg.norm(grad, axis=1), 1e-300)
    assert np.all(err < 1e-5), err.max()


@settings(max_examples=40)
@given(workspaces)
def test_value_in_unit_interval_and_scalar_path_agrees(params):
    nf, rng = _random_nf(*params)
    p = _random_free_points(nf, rng, 30)
    v = nf.value(p)
    # log V against eq. (3) as printed in 60-digit arithmetic (V itself rounds to 1.0
    # within 1e-16 of it, near the dipole plane for tiny eps_nh: log V keeps the value)
    log_v = nf.log_value(p)
    reference = np.array([printed_log_v(nf, q) for q in p])
    np.testing.assert_allclose(log_v, reference, rtol=1e-9, atol=1e-300)
    np.testing.assert_allclose(v, np.exp(reference), rtol=1e-9)
    grad = nf.gradient(p)
    f = nf.scalar_gradient()
    for i in range(len(p)):
        sv, *sg = f(*p[i])
        assert sv == pytest.approx(v[i], rel=1e-12, abs=1e-300)
        np.testing.assert_allclose(sg, grad[i], rtol=1e-10, atol=1e-300)


def test_no_overflow_or_precision_loss_for_k50_and_200_obstacles():
    rng = np.random.default_rng(7)
    obstacles = []
    while len(obstacles) < 200:
        c = rng.uniform(-130, 130, 3)
        if (
            np.linalg.norm(c) + 2 < 148
            and np.linalg.norm(c) > 10
            and all(np.linalg.norm(c - np.asarray(o)) > 4.5 for o, _ in obstacles)
        ):
            obstacles.append((tuple(c), 1.0))
    nf = _nf(obstacles, k=50.0, eps=1e-3)
    p = _random_free_points(nf, rng, 500)
    grad = nf.gradient(p)
    # log V keeps the information V itself cannot hold (1 - V below machine epsilon, G
    # beyond the float range): against eq. (3) as printed, in decimal arithmetic
    sample = p[::10]
    log_v = nf.log_value(sample)
    reference = np.array([printed_log_v(nf, q) for q in sample])
    np.testing.assert_allclose(log_v, reference, rtol=1e-9)
    # eq. (3) as printed in floats has no value here: gamma^50 and G overflow
    with np.errstate(over="ignore", invalid="ignore"):
        q = sample[0]
        g = np.prod([np.sum((q - o.center_ned) ** 2) - 9.0 for o in nf.workspace.obstacles])
        naive = np.sum(q**2) / (np.sum(q**2) ** 50.0 + g) ** (1 / 50.0)
    assert not np.isfinite(g) and not naive > 0.0
    # grad log V against decimal central differences of the printed log V (step 1e-6)
    step = 1e-6
    fd = np.array([[(printed_log_v(nf, q + e) - printed_log_v(nf, q - e)) / (2 * step)
                    for e in np.eye(3) * step] for q in sample[:10]])  # fmt: skip
    grad_log = grad[::10][:10] / np.exp(log_v[:10])[:, None]
    np.testing.assert_allclose(grad_log, fd, rtol=1e-6, atol=1e-6 * np.abs(fd).max())


def test_vectorised_over_a_million_points():
    nf = _nf([((-60.0, 60.0, 20.0), 15.0)] * 1, k=4.0)
    p = np.random.default_rng(1).uniform(-100, 100, size=(1_000_000, 3))
    v, grad = nf.value(p), nf.gradient(p)
    assert v.shape == (1_000_000,) and grad.shape == (1_000_000, 3)
    # every 1000th row against the plain-float implementation (a separate code path), and
    # the rows inside the obstacle are the defined V = 1, zero gradient
    scalar = nf.scalar_gradient()
    rows = np.arange(0, 1_000_000, 1000)
    expected = np.array([scalar(*q) for q in p[rows]])
    np.testing.assert_allclose(v[rows], expected[:, 0], rtol=1e-12)
    np.testing.assert_allclose(grad[rows], expected[:, 1:], rtol=1e-9, atol=1e-300)
    inside = nf.workspace.clearances(p)[0][:, 0] <= 0.0
    assert inside.sum() > 1000 and np.all(v[inside] == 1.0) and np.all(grad[inside] == 0.0)


def test_bounded_reach_keeps_the_surface_and_drops_a_distant_obstacle():
    """An obstacle of bounded reach (``reach`` D, examples/bounded_reach.py): near its surface
    the field is the paper's (V -> 1, the same outward direction); 45 units beyond its
    surface, with D = 5, it bends the field by 0.32 deg where the paper's term bends it by
    15.8 deg (target at the origin, obstacle r = 10 at (-60, 40, 0), point (-120, 0, 0))."""
    obstacle = (((-60.0, 40.0, 0.0), 10.0),)
    paper, bounded, free = _nf(obstacle), _nf(obstacle, reach=5.0), _nf()
    near = [[-60.0, 40.0 - 12.0 - 0.01, 0.0]]  # 0.01 outside the clearance surface
    assert bounded.value(near)[0] == pytest.approx(paper.value(near)[0], abs=1e-10)
    assert bounded.value(near)[0] > 1 - 1e-6
    cosine = np.dot(*(f.gradient(near)[0] / np.linalg.norm(f.gradient(near)[0])
                      for f in (paper, bounded)))  # fmt: skip
    assert cosine > 1 - 1e-9
    assert bounded.value([[-60.0, 40.0, 0.0]])[0] == 1.0  # inside: the same free space

    def bend_deg(nf) -> float:
        p = [[-120.0, 0.0, 0.0]]
        g, g_free = nf.gradient(p)[0], free.gradient(p)[0]
        cos = np.dot(g, g_free) / (np.linalg.norm(g) * np.linalg.norm(g_free))
        return math.degrees(math.acos(cos))

    assert bend_deg(paper) == pytest.approx(15.80, abs=0.01)
    assert bend_deg(bounded) == pytest.approx(0.320, abs=0.001)


def test_a_reach_per_obstacle_bounds_only_the_obstacles_given_one():
    """``reach = (5, None)``: the first obstacle's term bounded, the second's the paper's
    (as the gate field of dnf-fixedwing keeps its guard's), against the 60-digit form; the
    scalar paths agree."""
    nf = _nf((((-60.0, 40.0, 0.0), 10.0), ((40.0, -30.0, 5.0), 8.0)), reach=(5.0, None))
    points = _random_free_points(nf, np.random.default_rng(7), 40)
    reference = np.array([printed_log_v(nf, q) for q in points])
    np.testing.assert_allclose(nf.log_value(points), reference, rtol=1e-9)
    for other in ((5.0, 5.0), (None, None), (None, 5.0)):
        changed = dataclasses.replace(nf, reach=other)
        assert not np.allclose([printed_log_v(changed, q) for q in points[:5]], reference[:5])
    f, h = nf.scalar_gradient(), nf.scalar_hessian()
    grad = nf.gradient(points)
    for p, g in zip(points, grad, strict=True):
        np.testing.assert_allclose(f(*p)[1:], g, rtol=1e-10)
        np.testing.assert_allclose(h(*p)[1:4], g, rtol=1e-10)
