"""The discrete Fréchet distance's corridor and its proof (dnfsim.compare.frechet, above
CERTIFY_CELLS cells) against closed forms and the programme over every cell."""

from __future__ import annotations

import importlib
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from dnfsim.compare.frechet import CERTIFY_CELLS, discrete_frechet
from tests.dnfsim.compare.test_paths import brute_discrete_frechet

# the module, not the function dnfsim.compare re-exports under the same name
frechet_module = importlib.import_module("dnfsim.compare.frechet")

SIDE = 2 * (math.isqrt(CERTIFY_CELLS) // 2 + 50) + 1  # vertices: past the threshold, odd


def every_cell(p: np.ndarray, q: np.ndarray) -> float:
    """The programme over every cell of the grid (the band without a bound)."""
    return math.sqrt(frechet_module._banded_frechet2(p, q, math.inf))


def whole_grid(n: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    """A corridor that is the whole grid: every cell of every anti-diagonal."""
    k = np.arange(n + m - 1)
    return np.maximum(0, k - m + 1), np.minimum(k, n - 1)


# --- closed forms, through the corridor ------------------------------------------------------


def test_two_parallel_lines():
    # the same sampling 5 units apart: every coupling pays 5 at the ends, pairing i with i
    # pays 5 everywhere
    x = np.linspace(0.0, 100.0, SIDE)
    p = np.c_[x, np.zeros(SIDE), np.zeros(SIDE)]
    assert discrete_frechet(p, p + [0.0, 3.0, 4.0]) == pytest.approx(5.0, abs=1e-12)


def test_a_circle_against_a_concentric_circle():
    # the same angles on radii r and R: each outer vertex is R - r from its nearest inner
    # vertex (every coupling pays it), pairing equal angles pays no more
    a = np.linspace(0.0, 2.0 * np.pi, SIDE)
    ring = np.c_[np.cos(a), np.sin(a), np.zeros(SIDE)]
    assert discrete_frechet(3.0 * ring, 7.0 * ring) == pytest.approx(4.0, abs=1e-12)


def test_a_path_against_itself_reversed():
    # the first vertex is paired with the other's first, the far end: the path's length
    t = np.linspace(0.0, 1.0, SIDE)
    p = np.c_[40.0 * t, 30.0 * t, np.zeros(SIDE)]  # 50 units long
    assert discrete_frechet(p, p[::-1].copy()) == pytest.approx(50.0, abs=1e-12)


def test_a_bump_is_proven_by_its_vertex_and_a_backtrack_is_not():
    # a path with a bump of height h against the straight line: the bump's top vertex is h
    # from its nearest vertex of the line (proven in the corridor); a path that goes back
    # 2 units on the line: every vertex is on the other path, the distance is 1 (half the
    # backtrack), set by no vertex's nearest vertex, so the band decides; both as the
    # programme over every cell
    x = np.linspace(0.0, 100.0, SIDE)
    line = np.c_[x, np.zeros(SIDE), np.zeros(SIDE)]
    bump = line + np.c_[np.zeros(SIDE), 3.0 * np.exp(-(((x - 50.0) / 5.0) ** 2)), np.zeros(SIDE)]
    back = np.r_[np.linspace(0.0, 6.0, 600), np.linspace(6.0, 4.0, 200)[1:],
                 np.linspace(4.0, 10.0, 600)[1:]]  # fmt: skip
    straight = np.c_[np.linspace(0.0, 10.0, SIDE), np.zeros((SIDE, 2))]
    backtrack = np.c_[back, np.zeros((len(back), 2))]
    for p, q, proven in ((line, bump, True), (straight, backtrack, False)):
        corridor = frechet_module._corridor(p, q)
        end2 = frechet_module._corridor_frechet2(p, q, *corridor)
        assert frechet_module._certified(p, q, *corridor, end2) is proven
        assert discrete_frechet(p, q) == pytest.approx(every_cell(p, q), rel=1e-12)
    assert discrete_frechet(line, bump) == pytest.approx(3.0, rel=1e-9)
    assert discrete_frechet(straight, backtrack) == pytest.approx(1.0, abs=0.01)


def test_the_proof_needs_a_vertex_whose_nearest_vertex_is_that_far():
    # the cell (P, Q) is 2 apart, but P's nearest vertex of q (Q2) and Q's of p (P2) are
    # 1.9999 away, and the end pairs 0.1: no proof that every coupling pays 2; with Q2
    # and P2 farther than 2, P's does prove it, as an end pair 2 apart does
    p = np.array([[0.0, 0, 0], [5, 0, 0], [5, 3.9999, 0], [10, 0, 0]])
    q = np.array([[0.0, 0.1, 0], [5, -1.9999, 0], [5, 2, 0], [10, 0.1, 0]])
    whole = whole_grid(len(p), len(q))
    assert not frechet_module._certified(p, q, *whole, 4.0)
    farther = q.copy()
    farther[1, 1] = -2.1  # Q2 2.1 from P: P's nearest vertex is Q, 2 away
    assert frechet_module._certified(p, farther, *whole, 4.0)
    assert frechet_module._certified(p, q + [0, 1.9, 0], *whole, 4.0)  # the end pairs: 2
    near_ends = q.copy()
    near_ends[[0, -1], 1] = 1.9999  # the end pairs just short of 2 prove nothing either
    assert not frechet_module._certified(p, near_ends, *whole, 4.0)


# --- random sequences against the textbook programme ----------------------------------------


def sequences(max_vertices: int):
    elements = st.floats(-20.0, 20.0, allow_nan=False, width=64)
    return st.integers(2, max_vertices).flatmap(
        lambda n: arrays(np.float64, (n, 3), elements=elements)
    )


@given(sequences(20), sequences(20))
def test_the_corridor_bounds_the_distance(p, q):
    # the corridor's value is a coupling's (at or above the distance); the whole grid as
    # a corridor is the distance; a proven value is the distance
    exact2 = brute_discrete_frechet(p, q) ** 2
    corridor = frechet_module._corridor(p, q)
    end2 = frechet_module._corridor_frechet2(p, q, *corridor)
    assert end2 >= exact2 * (1.0 - 1e-12)
    whole = frechet_module._corridor_frechet2(p, q, *whole_grid(len(p), len(q)))
    assert whole == pytest.approx(exact2, rel=1e-12)
    if frechet_module._certified(p, q, *corridor, end2):
        assert end2 == pytest.approx(exact2, rel=1e-12)


@settings(max_examples=12)
@given(st.integers(0, 2**32 - 1), st.floats(0.0, 5.0))
def test_large_random_walks_against_every_cell(seed, offset):
    # a smooth random walk and a noisy copy of it, shifted and resampled: above the
    # threshold, whichever way it is decided, the programme over every cell's value
    rng = np.random.default_rng(seed)
    steps = np.cumsum(rng.normal(0.0, 0.3, (SIDE, 3)), axis=0)
    p = np.cumsum(steps, axis=0) * 0.01
    q = p[:: 1 + int(rng.integers(0, 2))] + [offset, 0.0, 0.0]
    q = q + rng.normal(0.0, 0.05, q.shape)
    if len(p) * len(q) <= CERTIFY_CELLS:
        q = np.r_[q, p[-len(p) // 2 :]]
    assert discrete_frechet(p, q) == pytest.approx(every_cell(p, q), rel=1e-12)
