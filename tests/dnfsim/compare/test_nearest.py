"""The nearest-segment and nearest-vertex search of the path metrics (the capsule hierarchy
of dnfsim.compare.crosstrack.Segments) against closed forms and testing every item."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from dnfsim.compare.crosstrack import MAX_PAIRS, Segments, distance_to_path
from dnfsim.compare.polyline import MERGE_RTOL, merge_repeats


def every_segment(x: np.ndarray, path: np.ndarray) -> np.ndarray:
    """(len(x), segments) distance of each point to each segment of ``path`` (one segment
    of zero length for a single vertex), written from the projection formula."""
    a = path[:-1] if len(path) > 1 else path
    b = path[1:] if len(path) > 1 else path
    ab = b - a
    ab2 = np.einsum("ij,ij->i", ab, ab)
    t = np.einsum("nmj,mj->nm", x[:, None] - a, ab) / np.where(ab2 > 0, ab2, 1.0)
    foot = a + np.clip(t, 0.0, 1.0)[..., None] * ab
    return np.linalg.norm(x[:, None] - foot, axis=2)


def circle(radius: float, n: int, phase: float = 0.0) -> np.ndarray:
    """A closed polygon of ``n`` vertices on a circle about the origin (z = 0)."""
    a = phase + 2.0 * np.pi * np.arange(n + 1) / n
    return np.c_[radius * np.cos(a), radius * np.sin(a), np.zeros(n + 1)]


# --- closed forms -------------------------------------------------------------------------


def test_a_line_beside_a_parallel_line():
    # integer vertices on the x axis, samples 5 units off it (3, 4): at every integer x the
    # two segments meeting there tie (exactly), the first is returned
    line = np.c_[np.arange(101.0), np.zeros(101), np.zeros(101)]
    x = np.arange(0.0, 100.25, 0.5)
    dist, index = distance_to_path(np.c_[x, np.full_like(x, 3.0), np.full_like(x, 4.0)], line)
    assert np.all(dist == 5.0)
    np.testing.assert_array_equal(index, np.maximum(np.ceil(x) - 1, 0))


def test_a_circle_against_a_concentric_circle():
    # the outer circle's points at the inner polygon's vertices are R - r from it, those
    # half-way between R - r cos(pi / n) (from the segment they face); an inner vertex is
    # (R - r) cos(pi / n) from the two outer edges meeting on its ray (nearer than their
    # vertex)
    r, big, n = 3.0, 7.0, 360
    inner = circle(r, n)
    at_vertices = circle(big, n)
    between = circle(big, n, np.pi / n)
    dist, index = distance_to_path(at_vertices, inner)
    np.testing.assert_allclose(dist, big - r, rtol=0, atol=1e-12)
    dist, index = distance_to_path(between, inner)
    np.testing.assert_allclose(dist, big - r * math.cos(math.pi / n), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(index[:-1], np.arange(n))  # the segment it faces
    dist, _ = distance_to_path(inner, at_vertices)
    np.testing.assert_allclose(dist, (big - r) * math.cos(math.pi / n), rtol=0, atol=1e-12)


def test_the_centre_of_a_circle_ties_every_segment():
    # every segment is r cos(pi / n) from the centre: no candidate can be dropped, the
    # worst case of the search; with more pairs than MAX_PAIRS the points are split
    r, n = 2.0, 4096
    centres = np.zeros((MAX_PAIRS // n + 100, 3))
    dist, _ = Segments(circle(r, n)).nearest(centres, chunk=len(centres))
    np.testing.assert_allclose(dist, r * math.cos(math.pi / n), rtol=1e-12)


def test_nearest_vertex_of_a_polygon():
    # with vertices=True the distance is to the vertices alone: r from the centre; from a
    # point of the circle half-way between two vertices, the chord 2 r sin(pi / 2n) to
    # either (not the sagitta to the segment between them)
    r, n = 2.0, 64
    poly = Segments(circle(r, n), vertices=True)
    np.testing.assert_allclose(poly.nearest(np.zeros((1, 3)))[0], r, rtol=1e-12)
    d, i = poly.nearest(circle(r, n, np.pi / n)[:-1])
    np.testing.assert_allclose(d, 2.0 * r * math.sin(math.pi / (2 * n)), rtol=1e-9)
    assert np.all((i == np.arange(n)) | (i == np.arange(1, n + 1)))


# --- random paths against testing every item -----------------------------------------------


def polylines(max_vertices: int, grid: bool):
    """Random 3D polylines; on a coarse grid repeats and exact ties are common."""
    if grid:
        elements = st.integers(-3, 3).map(float)
    else:
        elements = st.floats(-50.0, 50.0, allow_nan=False, width=64)
    return st.integers(1, max_vertices).flatmap(
        lambda n: arrays(np.float64, (n, 3), elements=elements)
    )


@given(polylines(80, grid=False), polylines(40, grid=False))
def test_distance_to_path_equals_every_segment(path, points):
    dist, index = distance_to_path(points, path)
    merged, first = merge_repeats(path)
    all_d = every_segment(points, merged)
    np.testing.assert_allclose(dist, all_d.min(axis=1), rtol=1e-12, atol=1e-12)
    # the index returned is a nearest segment's start, in the original numbering
    seg = np.searchsorted(first, index)
    assert np.all(first[seg] == index)
    np.testing.assert_allclose(all_d[np.arange(len(points)), seg], dist, rtol=1e-12, atol=1e-12)


@given(polylines(60, grid=True), polylines(30, grid=True))
def test_ties_go_to_the_first_nearest_segment(path, points):
    # on a coarse grid many segments tie: of the distances the search's own formula gives
    # every segment, the first at the minimum is returned (none dropped by the bounds)
    segments = Segments(path)
    dist, index = segments.nearest(points)
    n = len(segments.a)
    own = segments.distance_to_segments(
        np.repeat(points, n, axis=0), np.tile(np.arange(n), len(points))
    )
    own = own.reshape(len(points), n)
    np.testing.assert_array_equal(dist, own.min(axis=1))
    np.testing.assert_array_equal(index, np.argmin(own, axis=1))
    np.testing.assert_allclose(dist, every_segment(points, segments.vertices).min(axis=1),
                               rtol=1e-12, atol=1e-12)  # fmt: skip


@given(polylines(80, grid=False), polylines(40, grid=False))
def test_nearest_vertex_equals_every_vertex(path, points):
    merged = merge_repeats(path)[0]
    dist, index = Segments(path, vertices=True).nearest(points)
    all_d = np.linalg.norm(points[:, None] - merged[None], axis=2)
    np.testing.assert_allclose(dist, all_d.min(axis=1), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(all_d[np.arange(len(points)), index], dist, rtol=1e-12, atol=1e-12)


def test_a_path_at_rest_with_rounding_jitter_is_one_vertex():
    """A vehicle at rest in floating point moves by ~1e-12 units a sample: the vertices are
    one (within MERGE_RTOL (1 + max |x|) of arc length), so that a search against the path
    does not measure 30 000 segments a point; every distance moves by no more than that."""
    rng = np.random.default_rng(5)
    rest = np.array([-40.0, 25.0, 3.0]) + np.cumsum(rng.normal(0.0, 1e-12, (30_000, 3)), axis=0)
    tol = MERGE_RTOL * (1.0 + np.abs(rest).max())
    merged, first = merge_repeats(rest)
    assert len(merged) <= 2 and first[0] == 0
    points = rng.uniform(-60.0, 60.0, (200, 3))
    dist, _ = distance_to_path(points, rest)
    exact = np.linalg.norm(points[:, None] - rest[None, ::97], axis=2).min(axis=1)
    np.testing.assert_allclose(dist, exact, rtol=0.0, atol=tol)
    # a real motion of steps above the tolerance keeps every vertex
    moving = np.cumsum(np.full((1000, 3), 1e-6), axis=0)
    assert len(merge_repeats(moving)[0]) == 1000
