"""The Fréchet distance of two paths (order-aware; pure numpy): the shortest leash for
two walkers going forward along the two paths, computed as the discrete Fréchet distance
of both paths resampled by arc length, an upper bound of the continuous one at most
``resolution`` above it.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from dnfsim.compare.crosstrack import Segments
from dnfsim.compare.polyline import arc_fractions, arc_length, as_path, merge_repeats, resample

FRECHET_SAMPLES = 10_000  # default resampling: spacing = longer path length / this


def _fraction_coupling(p: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A discrete coupling (index pairs from (0, 0) to (n-1, m-1), one index stepping at a
    time): the two sequences walked in the order of their vertices' arc-length fractions."""
    fp, fq = arc_fractions(p), arc_fractions(q)
    step_p = np.argsort(np.r_[fp[1:], fq[1:]], kind="stable") < len(p) - 1
    return np.r_[0, np.cumsum(step_p)], np.r_[0, np.cumsum(~step_p)]


def discrete_frechet(p: np.ndarray, q: np.ndarray) -> float:
    r"""Discrete Fréchet distance of two vertex sequences (Eiter & Mannila, 1994), exact.

    .. math::

        d_F = \min_{\text{couplings}} \max_{(i, j)} \|p_i - q_j\|,

    over the monotone couplings from ``(0, 0)`` to ``(n-1, m-1)`` stepping ``i``, ``j`` or
    both by one.

    Parameters
    ----------
    p, q : (n, D), (m, D) vertex sequences (used as given, no resampling).

    Notes
    -----
    The dynamic programme ``D[i, j] = max(d_ij, min(D[i-1, j], D[i, j-1], D[i-1, j-1]))``
    runs over anti-diagonals ``i + j = k`` (one vectorised numpy step each, on squared
    distances), and only over a band of cells: given a bound ``e``, a cell whose ``D``
    exceeds ``e`` cannot lead to a coupling within ``e``, so each diagonal spans only the
    cells reachable from the previous ones within ``e``; every cell with ``D <= e`` is
    then exact (its best predecessor is within ``e`` too), so if the end cell is within
    ``e``, its value is the answer. ``e`` starts
    a quarter above a lower bound (the two end pairs; every vertex is paired with some
    vertex of the other sequence, so the largest nearest-vertex distance) and doubles on
    failure, up to an upper bound (the largest distance of the coupling walking both
    sequences by arc-length fraction), where it cannot fail. The cost is ``O((n + m) w)``
    for a band ``w`` cells wide (the cells within ``e`` of each other): narrow for two
    paths near each other, ``O(n m)`` at worst (a path against its reversal).
    """
    p = as_path(p, "p")
    q = as_path(q, "q")
    ip, iq = _fraction_coupling(p, q)
    diff = p[ip] - q[iq]
    upper2 = float(np.einsum("ij,ij->i", diff, diff).max())
    if upper2 == 0.0:
        return 0.0
    upper2 *= 1.0 + 1e-9  # slack for rounding: a wider band only costs time
    lower = max(
        float(np.linalg.norm(p[0] - q[0])),
        float(np.linalg.norm(p[-1] - q[-1])),
        float(Segments(q, vertices=True).nearest(p)[0].max()),
        float(Segments(p, vertices=True).nearest(q)[0].max()),
    )
    bound2 = (1.25 * lower) ** 2 if lower > 0.0 else upper2 / 256.0
    while True:
        bound2 = min(bound2, upper2)
        end2 = _banded_frechet2(p, q, bound2)
        if end2 is not None:
            return float(np.sqrt(end2))
        if bound2 == upper2:
            raise RuntimeError("discrete_frechet: no coupling within the upper bound (a bug)")
        bound2 *= 4.0


def _banded_frechet2(p: np.ndarray, q: np.ndarray, bound2: float) -> float | None:
    """``D[n-1, m-1]`` (squared, exact) of :func:`discrete_frechet`'s programme restricted
    to the cells reachable within ``bound2``; ``None`` if some diagonal has no cell within
    it (the last diagonal is the end cell: the distance is then above the bound)."""
    n, m = len(p), len(q)
    qr = np.ascontiguousarray(q[::-1])
    inf = np.inf
    # three rotating diagonals; entry i + 1 holds cell i (entry 0 stays inf: "i = -1")
    diag = [np.full(n + 1, inf) for _ in range(3)]
    written = [(0, -1)] * 3  # range of cells written in each buffer (reset before reuse)
    diag[0][1] = np.sum((p[0] - q[0]) ** 2)
    written[0] = (0, 0)
    if diag[0][1] > bound2:
        return None
    lo1, hi1 = 0, 0  # first and last cell within the bound on diagonal k - 1
    lo2, hi2 = n, -1  # ... on diagonal k - 2 (none yet)
    for k in range(1, n + m - 1):
        prev1, prev2, cur = diag[(k - 1) % 3], diag[(k - 2) % 3], diag[k % 3]
        a = max(k - m + 1, min(lo1, lo2 + 1))
        b = min(k, n - 1, max(hi1, hi2) + 1)
        w0, w1 = written[k % 3]
        cur[w0 + 1 : w1 + 2] = inf
        written[k % 3] = (a, b)
        e = p[a : b + 1] - qr[m - 1 - k + a : m - k + b]  # cells (i, k - i), i = a..b
        best = cur[a + 1 : b + 2]
        np.minimum(prev1[a + 1 : b + 2], prev1[a : b + 1], out=best)  # (i, j-1), (i-1, j)
        np.minimum(best, prev2[a : b + 1], out=best)  # from (i-1, j-1)
        np.maximum(best, np.einsum("ij,ij->i", e, e), out=best)
        # cells above the bound stay (they only lead to cells above it), but bound the band
        kept = best <= bound2
        first = int(kept.argmax())
        if not kept[first]:
            return None
        lo2, hi2 = lo1, hi1
        lo1, hi1 = a + first, b - int(kept[::-1].argmax())
    return float(diag[(n + m - 2) % 3][n])


class FrechetResult(NamedTuple):
    """The Fréchet distance of two polylines as the discrete one of their resampled vertices.

    The continuous Fréchet distance F satisfies ``distance - resolution <= F <= distance``.
    """

    distance: float
    resolution: float  # half the sum of the two longest resampled segments
    samples: tuple[int, int]  # vertices after resampling


def frechet(
    path_a: np.ndarray, path_b: np.ndarray, max_spacing: float | None = None
) -> FrechetResult:
    r"""Fréchet distance between two polylines (order-aware), with a guaranteed error bound.

    Both paths are resampled by arc length (:func:`resample`, the same curves with extra
    vertices, at most ``max_spacing`` apart) and the discrete Fréchet distance of the
    vertex sequences is computed exactly (:func:`discrete_frechet`).

    Parameters
    ----------
    path_a, path_b : (N, D), (M, D) polylines, N, M >= 1.
    max_spacing : longest segment after resampling; default the longer path's length
        divided by ``FRECHET_SAMPLES`` (10 000).

    Returns
    -------
    FrechetResult
        ``distance`` the discrete value, and ``resolution`` = ``(delta_a + delta_b) / 2``
        with ``delta`` the longest segment of each resampled path
        (``<= max_spacing``); the continuous Fréchet distance F lies in
        ``[distance - resolution, distance]``.

    Notes
    -----
    Error bound. *Upper*: a discrete coupling, read as a piecewise-linear continuous one,
    has at each step a distance between two points moving linearly (or one fixed), which
    is convex, so at most its largest vertex pair: ``F <= d_F``. *Lower*: take a continuous
    coupling of cost F + e and pair, at each instant, the vertices nearest in arc length to
    the two coupled points (each within half a segment); the indices move forward by at
    most one at a time, so this is a discrete coupling, of cost at most
    ``F + e + (delta_a + delta_b) / 2``.
    """
    a = merge_repeats(as_path(path_a, "path_a"))[0]
    b = merge_repeats(as_path(path_b, "path_b"))[0]
    if max_spacing is None:
        longest = max(float(arc_length(a)[-1]), float(arc_length(b)[-1]))
        max_spacing = longest / FRECHET_SAMPLES if longest > 0.0 else 1.0
    ra, rb = resample(a, max_spacing), resample(b, max_spacing)
    delta = [float(np.linalg.norm(np.diff(r, axis=0), axis=1).max(initial=0.0)) for r in (ra, rb)]
    return FrechetResult(discrete_frechet(ra, rb), 0.5 * sum(delta), (len(ra), len(rb)))
