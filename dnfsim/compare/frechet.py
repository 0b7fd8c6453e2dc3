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
CERTIFY_CELLS = 1_000_000  # discrete_frechet(): above this n m, the corridor is tried first
COARSE_VERTICES = 512  # discrete_frechet(): vertices of each sequence the corridor is drawn from
CORRIDOR_BLOCK = 64  # diagonals of the corridor whose distances are computed at once
CORRIDOR_CELLS = 4_000_000  # discrete_frechet(): the largest corridor tried
LOWER_BOUND_VERTICES = 4096  # discrete_frechet(): about this many vertices bound it below
CERTIFY_TRIES = 64  # cells at the corridor's value tried as the proof that it is the distance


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
    ``e``, its value is the answer. Without the corridor below, ``e`` starts
    a quarter above a lower bound (the two end pairs; every vertex is paired with some
    vertex of the other sequence, so the largest nearest-vertex distance, of every
    vertex or, for long sequences, of about :data:`LOWER_BOUND_VERTICES`) and doubles on
    failure, up to an upper bound (the largest distance of the coupling walking both
    sequences by arc-length fraction), where it cannot fail. The cost is ``O((n + m) w)``
    for a band ``w`` cells wide (the cells within ``e`` of each other): narrow for two
    paths near each other, ``O(n m)`` at worst (a path against its reversal).

    Most often one vertex's excursion sets the distance: its distance to the nearest
    vertex of the other sequence, which every coupling pays. Above :data:`CERTIFY_CELLS`
    cells (and up to :data:`CORRIDOR_CELLS` in the corridor) the programme is therefore
    first run inside a corridor of the grid
    (:func:`_corridor`: the optimal coupling of every few vertices, widened; ``~ 4 max(n,
    m) / COARSE_VERTICES`` cells wide instead of the band): its value U is that of a
    coupling, an upper bound; if a cell at U pairs a vertex whose nearest vertex of the
    other sequence is at U (to a relative ``1e-12``, :func:`_certified`), U is also a
    lower bound, and the answer (at most ``1e-12`` relative above the distance: the same
    to rounding). Otherwise the band's programme runs as above, at U.
    """
    p = as_path(p, "p")
    q = as_path(q, "q")
    ip, iq = _fraction_coupling(p, q)
    diff = p[ip] - q[iq]
    upper2 = float(np.einsum("ij,ij->i", diff, diff).max())
    if upper2 == 0.0:
        return 0.0
    upper2 *= 1.0 + 1e-9  # slack for rounding: a wider band only costs time
    corridor = _corridor(p, q) if len(p) * len(q) > CERTIFY_CELLS else None
    if corridor is not None:
        end2 = _corridor_frechet2(p, q, *corridor)  # a coupling's: an upper bound
        if _certified(p, q, *corridor, end2):
            return float(np.sqrt(end2))
        upper2 = bound2 = min(upper2, end2 * (1.0 + 1e-9))  # the band cannot fail within it
    else:
        step = max(1, max(len(p), len(q)) // LOWER_BOUND_VERTICES)  # any vertices bound it
        lower = max(
            float(np.linalg.norm(p[0] - q[0])),
            float(np.linalg.norm(p[-1] - q[-1])),
            float(Segments(q, vertices=True).nearest(p[::step])[0].max()),
            float(Segments(p, vertices=True).nearest(q[::step])[0].max()),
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


def _optimal_coupling(p: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """An optimal coupling of two short sequences (``(i, j)`` index arrays from ``(0, 0)``
    to ``(n-1, m-1)``): the whole programme of :func:`discrete_frechet` kept (``n m``
    cells), then walked back from the end along the best predecessors."""
    n, m = len(p), len(q)
    big = np.full((n + 1, m + 1), np.inf)  # big[i + 1, j + 1] = D[i, j]; row, column 0 inf
    big[1, 1] = np.sum((p[0] - q[0]) ** 2)
    for k in range(1, n + m - 1):
        i = np.arange(max(0, k - m + 1), min(k, n - 1) + 1)
        j = k - i
        e = p[i] - q[j]
        before = np.minimum(np.minimum(big[i, j + 1], big[i + 1, j]), big[i, j])
        big[i + 1, j + 1] = np.maximum(before, np.einsum("ij,ij->i", e, e))
    i, j = n - 1, m - 1
    steps = [(i, j)]
    while i or j:  # the diagonal step first on a tie
        i, j = min(((i - 1, j - 1), (i - 1, j), (i, j - 1)), key=lambda c: big[c[0] + 1, c[1] + 1])
        steps.append((i, j))
    ij = np.array(steps[::-1])
    return ij[:, 0], ij[:, 1]


def _corridor(p: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Per anti-diagonal ``k`` of the ``n x m`` grid, the first and last cell ``i`` of a
    corridor around a good coupling: the optimal coupling of every ``s``-th vertex of each
    sequence (about :data:`COARSE_VERTICES` of each), drawn on the full grid, ``2 s + 8``
    cells either side; ``None`` for one vertex, or where the corridor would hold more
    than :data:`CORRIDOR_CELLS` cells (long sequences: their band is cheaper to run)."""
    n, m = len(p), len(q)
    sp, sq = -(-n // COARSE_VERTICES), -(-m // COARSE_VERTICES)
    width = 2 * max(sp, sq) + 8
    if min(n, m) < 2 or (n + m) * (2 * width + 1) > CORRIDOR_CELLS:
        return None
    ip, iq = np.r_[np.arange(0, n - 1, sp), n - 1], np.r_[np.arange(0, m - 1, sq), m - 1]
    ci, cj = _optimal_coupling(p[ip], q[iq])
    fi, fj = ip[ci], iq[cj]
    k = np.arange(n + m - 1)
    centre = np.interp(k, fi + fj, fi)  # fi + fj increases along the coupling
    lo = np.maximum(np.floor(centre - width), np.maximum(0, k - m + 1)).astype(int)
    hi = np.minimum(np.ceil(centre + width), np.minimum(k, n - 1)).astype(int)
    return lo, hi


def _corridor_frechet2(p: np.ndarray, q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float:
    """The squared cost of the best coupling inside a corridor (cells ``lo[k] .. hi[k]`` of
    each anti-diagonal ``k``, both stepping by 0 or 1 from one diagonal to the next):
    :func:`discrete_frechet`'s programme with every other cell infinite, so the distance
    or above it.

    Each diagonal is stored from its first cell on, after one infinite entry (its cell
    ``lo - 1``) and followed by one (its cell ``hi + 1``): all a later diagonal reads
    outside the corridor. The squared distances are computed a block of diagonals at a
    time."""
    n, m = len(p), len(q)
    lo_, hi_ = lo.tolist() + [0], hi.tolist()  # lo_[-1]: diagonal -1 (infinite) at 0
    diag = [np.full(int((hi - lo).max()) + 3, np.inf) for _ in range(3)]  # t + 1: cell lo + t
    diag[0][1] = float(np.sum((p[0] - q[0]) ** 2))
    for start, stop, first, _, _, d2 in _corridor_blocks(p, q, lo, hi, 1):
        for k in range(start, stop):
            cur, prev1, prev2 = diag[k % 3], diag[(k - 1) % 3], diag[(k - 2) % 3]
            c, o1, o2 = lo_[k], lo_[k] - lo_[k - 1] + 1, lo_[k] - lo_[k - 2]  # o: entry of c
            wk = hi_[k] - c + 1
            best = cur[1 : wk + 1]
            # from (i, j - 1) and (i - 1, j) on diagonal k - 1, (i - 1, j - 1) on k - 2
            np.minimum(prev1[o1 : o1 + wk], prev1[o1 - 1 : o1 - 1 + wk], out=best)
            np.minimum(best, prev2[o2 : o2 + wk], out=best)
            f = first[k - start]
            np.maximum(best, d2[f : f + wk], out=best)
            cur[wk + 1] = np.inf
    return float(diag[(n + m - 2) % 3][n - lo_[n + m - 2]])


def _corridor_blocks(p: np.ndarray, q: np.ndarray, lo: np.ndarray, hi: np.ndarray, k0: int):
    """The corridor's cells, :data:`CORRIDOR_BLOCK` diagonals at a time from diagonal
    ``k0``: ``(start, stop, first, i, j, d2)`` with, for the diagonals ``start .. stop - 1``,
    where each one's cells start in the flat ``i``, ``j`` (the cells) and ``d2`` (their
    squared distances)."""
    width = hi - lo + 1
    for start in range(k0, len(p) + len(q) - 1, CORRIDOR_BLOCK):
        stop = min(start + CORRIDOR_BLOCK, len(p) + len(q) - 1)
        w = width[start:stop]
        first = np.cumsum(w) - w
        i = np.repeat(lo[start:stop] - first, w) + np.arange(int(w.sum()))
        j = np.repeat(np.arange(start, stop), w) - i
        e = p[i] - q[j]
        yield start, stop, first.tolist(), i, j, np.einsum("ij,ij->i", e, e)


def _certified(p: np.ndarray, q: np.ndarray, lo: np.ndarray, hi: np.ndarray, end2: float) -> bool:
    """Whether every coupling costs at least ``end2`` (squared, to a relative ``1e-12``):
    an end pair is that far, or a cell of the corridor at ``end2`` pairs a vertex whose
    nearest vertex of the other sequence is that far (every coupling pairs it with some
    vertex). The first :data:`CERTIFY_TRIES` such cells are tried."""
    ends = (p[0] - q[0], p[-1] - q[-1])  # every coupling pays its two end pairs
    if max(float(e @ e) for e in ends) >= end2 * (1.0 - 1e-12):
        return True
    tries = CERTIFY_TRIES
    for _, _, _, i, j, d2 in _corridor_blocks(p, q, lo, hi, 0):
        for c in np.flatnonzero(np.abs(d2 - end2) <= 1e-12 * end2)[:tries]:
            for x, others in ((p[i[c]], q), (q[j[c]], p)):
                e = others - x
                if np.einsum("ij,ij->i", e, e).min() >= end2 * (1.0 - 1e-12):
                    return True
            tries -= 1
        if tries <= 0:
            return False
    return False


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
    vertex sequences is computed exactly (:func:`discrete_frechet`; where its corridor
    proves the value, to a relative 1e-12: a coupling's cost, so still an upper bound).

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
