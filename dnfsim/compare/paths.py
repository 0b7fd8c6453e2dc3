"""Distances between two paths (pure numpy/scipy), in the paths' own units.

A *path* is a polyline: ``(N, D)`` vertices (``D = 3`` here, any ``D`` works), joined by
straight segments; where times are given, the motion between two samples is taken as
linear in time (the same polyline, traversed at constant speed on each segment). The
metrics, from the weakest to the strictest notion of "the same path":

* :func:`distance_to_path` (cross-track): each flown *sample* to the nearest point of the
  reference polyline. One-sided and order-blind: a loop near the reference is cheap,
  and parts of the reference the flight skipped cost nothing.
* :func:`hausdorff`: the symmetric Hausdorff distance of the two polylines (every point of
  each within it of the other), to a stated absolute tolerance. Order-blind.
* :func:`frechet`: the Fréchet distance (the shortest leash for two walkers going forward
  along the two paths), computed as the discrete Fréchet distance of both paths resampled
  by arc length; it is an upper bound of the continuous one, at most ``resolution`` above.
* :func:`aligned_arclength`: the points at equal fractions of each path's length compared.
* :func:`aligned_time`: the positions at equal times compared (speed matters).

:func:`path_metrics` returns all of them for a reference and a flown path.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.spatial import cKDTree

MAX_PAIRS = 2_000_000  # candidate (point, segment) pairs evaluated at once
FRECHET_SAMPLES = 10_000  # default resampling: spacing = longer path length / this
HAUSDORFF_RTOL = 1e-9  # default tolerance of hausdorff(): this times the paths' extent
MAX_HALVINGS = 200  # hausdorff(): bound on the refinement rounds (each halves the segments)


# --- inputs -------------------------------------------------------------------------------


def _as_path(points, name: str = "path") -> np.ndarray:
    """``points`` as a finite ``(N, D)`` float array with ``N >= 1``, else ValueError."""
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or len(p) == 0:
        raise ValueError(f"{name}: expected an (N, D) array with N >= 1, got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"{name}: non-finite coordinates")
    return p


def merge_repeats(path: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The path without consecutive repeated vertices, and the original index of each kept one.

    A vehicle at rest repeats its position; the polyline is the same without the repeats
    (zero-length segments carry no direction). A path of one point or of one repeated
    point becomes a single vertex.
    """
    keep = np.r_[True, np.any(path[1:] != path[:-1], axis=1)]
    return path[keep], np.flatnonzero(keep)


def arc_length(path: np.ndarray) -> np.ndarray:
    """(N,) cumulative length along the polyline from its first vertex (``[0]`` for a point)."""
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    return np.r_[0.0, np.cumsum(seg)]


# --- nearest points on a polyline ---------------------------------------------------------


class _Segments:
    """k-d trees over a polyline's segments for exact point-to-polyline distances.

    Built once per polyline (repeated vertices merged), queried by :meth:`nearest` any
    number of times. A polyline of one vertex is one segment of zero length.
    """

    def __init__(self, path: np.ndarray):
        self.vertices, self.first = merge_repeats(path)
        v = self.vertices
        if len(v) > 1:
            self.a, self.ab = v[:-1], v[1:] - v[:-1]
        else:
            self.a, self.ab = v, np.zeros_like(v)
        self.ab2 = np.maximum(np.einsum("ij,ij->i", self.ab, self.ab), 1e-300)
        length = np.sqrt(self.ab2)
        # classes [4^c, 4^(c+1)) times the longest, c = -1 holding the longest itself
        size_class = np.floor(np.log(length / length.max()) / np.log(4.0)).clip(-12, -1)
        self.classes = []  # (tree of the midpoints, their segment indices, half the longest)
        for c in np.unique(size_class):
            members = np.flatnonzero(size_class == c)
            mid = self.a[members] + 0.5 * self.ab[members]
            self.classes.append((cKDTree(mid), members, 0.5 * float(length[members].max())))

    def nearest(self, points: np.ndarray, chunk: int = 1024) -> tuple[np.ndarray, np.ndarray]:
        """Distance of each point to the polyline and the index of its nearest segment
        (of the merged vertices; the first one at the minimum)."""
        dist = np.empty(len(points))
        index = np.empty(len(points), dtype=int)
        for lo in range(0, len(points), chunk):
            hi = min(lo + chunk, len(points))
            dist[lo:hi], index[lo:hi] = self._nearest_chunk(points[lo:hi])
        return dist, index

    def distance_to_segments(self, points: np.ndarray, segments: np.ndarray) -> np.ndarray:
        """Distance of ``points[i]`` to segment ``segments[i]`` (exact)."""
        a, ab = self.a[segments], self.ab[segments]
        s = np.clip(np.einsum("ij,ij->i", points - a, ab) / self.ab2[segments], 0.0, 1.0)
        return np.linalg.norm(points - (a + s[:, None] * ab), axis=1)

    def _nearest_chunk(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`nearest` for one chunk of points (split further if it has too many
        candidate segments)."""
        classes = self.classes
        bound = np.min([tree.query(p)[0] for tree, _, _ in classes], axis=0) * (1.0 + 1e-12)
        reach = [bound + half + 1e-12 for _, _, half in classes]  # 1e-12: rounding
        counts = [tree.query_ball_point(p, r, return_length=True) for (tree, _, _), r in
                  zip(classes, reach, strict=True)]  # fmt: skip
        if len(p) > 1 and int(np.sum(counts)) > MAX_PAIRS:
            mid = len(p) // 2
            d_lo, i_lo = self._nearest_chunk(p[:mid])
            d_hi, i_hi = self._nearest_chunk(p[mid:])
            return np.r_[d_lo, d_hi], np.r_[i_lo, i_hi]
        best = np.full(len(p), np.inf)
        arg = np.full(len(p), len(self.a))
        for (tree, members, _), r, n in zip(classes, reach, counts, strict=True):
            has = np.flatnonzero(n)
            if has.size == 0:
                continue
            found = tree.query_ball_point(p, r, return_sorted=False)
            rows = np.repeat(np.arange(len(p)), n)  # grouped by point
            cols = members[np.concatenate(found).astype(int)]
            d = self.distance_to_segments(p[rows], cols)
            starts = (np.cumsum(n) - n)[has]
            c_best = np.minimum.reduceat(d, starts)
            tie = d == np.repeat(c_best, n[has])
            c_arg = np.minimum.reduceat(np.where(tie, cols, len(self.a)), starts)
            # the classes are disjoint: keep the nearer, the lower segment index on a tie
            better = (c_best < best[has]) | ((c_best == best[has]) & (c_arg < arg[has]))
            best[has[better]], arg[has[better]] = c_best[better], c_arg[better]
        return best, arg


def distance_to_path(points: np.ndarray, path: np.ndarray, chunk: int = 1024) -> tuple:
    """For each point, the distance to a polyline and the index of its nearest segment start.

    This is the *cross-track* distance of a flown path's samples from a reference path. It
    is one-sided and blind to order: a loop near the reference is cheap (only its distance
    from the reference counts, not the time or length spent in it) and parts of the
    reference the flown path skipped cost nothing; see :func:`hausdorff` and
    :func:`frechet` for the metrics that see them.

    Parameters
    ----------
    points : (N, D) the samples.
    path : (M, D) with M >= 1, the polyline.
    chunk : points per vectorised batch.

    Returns
    -------
    dist : (N,) exact Euclidean distance of each point to the polyline (to rounding).
    index : (N,) index into ``path`` of the start of the nearest segment.

    Notes
    -----
    Exact, without testing every segment: a segment of length L is at least (its
    midpoint's distance - L / 2) away, and the nearest midpoint is an upper bound d of the
    distance; so only segments with a midpoint within d + L / 2 can be the nearest. k-d
    trees of the midpoints, one per class of segment lengths (a factor 4 apart), find them.
    Repeated vertices (a vehicle at rest) are merged first; the index returned is then
    the first of the repeats.
    """
    segments = _Segments(np.asarray(path, dtype=float))
    dist, index = segments.nearest(np.asarray(points, dtype=float), chunk)
    return dist, segments.first[index]


# --- Hausdorff ----------------------------------------------------------------------------


def _segment_bounds(seg_a, seg_b, da, db, ta, tb, dst: _Segments) -> np.ndarray:
    r"""Upper bound of the distance to ``dst`` over each segment ``[seg_a, seg_b]``.

    With ``f(x) = d(x, dst)``, ``g_A(x)`` the distance to A's nearest segment and ``g_B``
    to B's: ``f <= min(g_A, g_B)`` on the segment, and ``g_A``, ``g_B`` are convex along it
    (distance to a convex set), so each lies below its chord; the largest value of the
    smaller of the two chords is at their crossing. Also ``f`` is 1-Lipschitz: at most
    ``(f(A) + f(B) + L) / 2``. Both are rigorous bounds (to rounding); the smaller is
    returned.
    """
    da2 = dst.distance_to_segments(seg_b, ta)  # g_A at B (>= db)
    db2 = dst.distance_to_segments(seg_a, tb)  # g_B at A (>= da)
    rise_a = np.maximum(db2 - da, 0.0)  # chord_B - chord_A at A
    rise_b = np.maximum(da2 - db, 0.0)  # chord_A - chord_B at B
    total = rise_a + rise_b
    cross = np.divide(rise_a, total, out=np.zeros_like(total), where=total > 0.0)
    chord = da + (da2 - da) * cross
    length = np.linalg.norm(seg_b - seg_a, axis=1)
    return np.maximum(np.minimum(chord, 0.5 * (da + db + length)), np.maximum(da, db))


def _directed_hausdorff(src: np.ndarray, nearest: tuple, dst: _Segments, atol: float):
    """``(lower, upper)`` of the sup over the polyline ``src`` (merged) of the distance to
    ``dst``, with ``upper - lower <= atol``; ``nearest`` is ``dst.nearest(src)``."""
    d, seg = nearest
    best = float(d.max())
    if len(src) == 1:
        return best, best
    a, b, da, db, ta, tb = src[:-1], src[1:], d[:-1], d[1:], seg[:-1], seg[1:]
    for _ in range(MAX_HALVINGS):
        bound = _segment_bounds(a, b, da, db, ta, tb, dst)
        open_ = bound > best + atol
        if not open_.any():
            return best, max(best, float(bound.max()))
        a, b, da, db, ta, tb = (x[open_] for x in (a, b, da, db, ta, tb))
        mid = 0.5 * (a + b)
        dm, tm = dst.nearest(mid)
        best = max(best, float(dm.max()))
        a, b = np.r_[a, mid], np.r_[mid, b]
        da, db, ta, tb = np.r_[da, dm], np.r_[dm, db], np.r_[ta, tm], np.r_[tm, tb]
    return best, max(best, float(_segment_bounds(a, b, da, db, ta, tb, dst).max()))


class HausdorffResult(NamedTuple):
    """The symmetric Hausdorff distance of two polylines and its two directed parts.

    ``distance = max(a_to_b, b_to_a)``; each value is attained at a point of its path
    (a lower bound of the true value) and at most ``tolerance`` below it.
    """

    distance: float
    a_to_b: float  # sup over the polyline a of the distance to b
    b_to_a: float
    tolerance: float  # each true value is within this above the returned one


def hausdorff(path_a: np.ndarray, path_b: np.ndarray, atol: float | None = None) -> HausdorffResult:
    r"""Symmetric Hausdorff distance between two polylines (continuous, not vertex-sampled).

    .. math::

        H(A, B) = \max\Big(\sup_{x \in A} d(x, B),\ \sup_{y \in B} d(y, A)\Big),

    with ``d(x, B)`` the exact distance from a point to the polyline B
    (:func:`distance_to_path`) and the suprema over every point of the segments.

    Parameters
    ----------
    path_a, path_b : (N, D), (M, D) polylines, N, M >= 1 (repeated vertices allowed).
    atol : absolute tolerance; default ``1e-9`` times the extent (bounding-box diagonal)
        of both paths.

    Returns
    -------
    HausdorffResult
        ``distance`` with ``distance <= H <= distance + tolerance`` and ``tolerance <=
        atol``; ``a_to_b`` (sup over A of the distance to B) and ``b_to_a`` to the same
        tolerance. Each value is attained at a point of its path.

    Notes
    -----
    The vertices alone only bound H from below: along a segment of length L the distance
    can rise up to L / 2 above its ends (1-Lipschitz), e.g. a segment bridging a gap
    of B. Each segment is therefore given a rigorous upper bound (the crossing of the
    chords of the distances to its two ends' nearest segments, which are convex along it,
    or the Lipschitz bound) and split at its midpoint while that bound exceeds the largest
    distance found so far by more than ``atol``. Where the distance is flat (parallel
    paths) the bound is tight at once or after a few splits; at a ridge (equidistant from
    two parts of the other path) each split halves the gap, but only the few segments
    that can hold the maximum are refined.
    """
    a = merge_repeats(_as_path(path_a, "path_a"))[0]
    b = merge_repeats(_as_path(path_b, "path_b"))[0]
    seg_a, seg_b = _Segments(a), _Segments(b)
    return _hausdorff(a, b, seg_a, seg_b, seg_b.nearest(a), seg_a.nearest(b), atol)


def _hausdorff(a, b, seg_a, seg_b, near_a, near_b, atol: float | None) -> HausdorffResult:
    """:func:`hausdorff` of merged paths with their segment indexes and vertex distances."""
    if atol is None:
        both = np.r_[a, b]
        atol = HAUSDORFF_RTOL * max(float(np.linalg.norm(both.max(0) - both.min(0))), 1e-300)
    if not atol > 0.0:
        raise ValueError(f"atol: must be > 0, got {atol}")
    ab, ab_upper = _directed_hausdorff(a, near_a, seg_b, atol)
    ba, ba_upper = _directed_hausdorff(b, near_b, seg_a, atol)
    return HausdorffResult(max(ab, ba), ab, ba, max(ab_upper - ab, ba_upper - ba))


# --- Fréchet ------------------------------------------------------------------------------


def resample(path: np.ndarray, max_spacing: float) -> np.ndarray:
    """The same polyline with vertices added so that no segment is longer than ``max_spacing``.

    Every original vertex is kept (repeats merged); a segment of length L is cut into
    ``ceil(L / max_spacing)`` equal parts.
    """
    if not max_spacing > 0.0:
        raise ValueError(f"max_spacing: must be > 0, got {max_spacing}")
    path = merge_repeats(_as_path(path))[0]
    if len(path) == 1:
        return path
    step = np.diff(path, axis=0)
    parts = np.maximum(np.ceil(np.linalg.norm(step, axis=1) / max_spacing), 1).astype(int)
    seg = np.repeat(np.arange(len(step)), parts)
    k = np.arange(len(seg)) - np.repeat(np.cumsum(parts) - parts, parts)
    return np.r_[path[seg] + (k / parts[seg])[:, None] * step[seg], path[-1:]]


def _fraction_coupling(p: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A discrete coupling (index pairs from (0, 0) to (n-1, m-1), one index stepping at a
    time): the two sequences walked in the order of their vertices' arc-length fractions."""
    fp, fq = _fractions(p), _fractions(q)
    step_p = np.argsort(np.r_[fp[1:], fq[1:]], kind="stable") < len(p) - 1
    return np.r_[0, np.cumsum(step_p)], np.r_[0, np.cumsum(~step_p)]


def _fractions(path: np.ndarray) -> np.ndarray:
    """Arc-length fraction of each vertex: 0 ... 1 (all 0 for a path of zero length)."""
    s = arc_length(path)
    if s[-1] == 0.0:
        return s
    f = s / s[-1]
    f[-1] = 1.0
    return f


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
    p = _as_path(p, "p")
    q = _as_path(q, "q")
    ip, iq = _fraction_coupling(p, q)
    diff = p[ip] - q[iq]
    upper2 = float(np.einsum("ij,ij->i", diff, diff).max())
    if upper2 == 0.0:
        return 0.0
    upper2 *= 1.0 + 1e-9  # slack for rounding: a wider band only costs time
    lower = max(
        float(np.linalg.norm(p[0] - q[0])),
        float(np.linalg.norm(p[-1] - q[-1])),
        float(cKDTree(q).query(p)[0].max()),
        float(cKDTree(p).query(q)[0].max()),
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
    a = merge_repeats(_as_path(path_a, "path_a"))[0]
    b = merge_repeats(_as_path(path_b, "path_b"))[0]
    if max_spacing is None:
        longest = max(float(arc_length(a)[-1]), float(arc_length(b)[-1]))
        max_spacing = longest / FRECHET_SAMPLES if longest > 0.0 else 1.0
    ra, rb = resample(a, max_spacing), resample(b, max_spacing)
    delta = [float(np.linalg.norm(np.diff(r, axis=0), axis=1).max(initial=0.0)) for r in (ra, rb)]
    return FrechetResult(discrete_frechet(ra, rb), 0.5 * sum(delta), (len(ra), len(rb)))


# --- aligned deviations -------------------------------------------------------------------


class Deviation(NamedTuple):
    """Largest and root-mean-square distance between two aligned paths, over the alignment
    parameter (arc-length fraction or time), both exact for piecewise-linear paths."""

    max: float
    rms: float


def _deviation(s: np.ndarray, delta: np.ndarray) -> Deviation:
    """Max and RMS over ``[s[0], s[-1]]`` of ``|delta(s)|`` with ``delta`` linear between the
    breakpoints ``s`` (the max is at a breakpoint; the mean square integrates exactly)."""
    sq = np.einsum("ij,ij->i", delta, delta)
    largest = float(np.sqrt(sq.max()))
    span = float(s[-1] - s[0])
    if span <= 0.0:
        return Deviation(largest, largest)
    cross = np.einsum("ij,ij->i", delta[:-1], delta[1:])
    integral = float(np.sum(np.diff(s) * (sq[:-1] + cross + sq[1:])) / 3.0)
    return Deviation(largest, float(np.sqrt(max(integral, 0.0) / span)))


def _interp(s: np.ndarray, knots: np.ndarray, path: np.ndarray) -> np.ndarray:
    """Points at parameters ``s`` of a path linear between ``(knots[i], path[i])``."""
    return np.stack([np.interp(s, knots, path[:, c]) for c in range(path.shape[1])], axis=1)


def aligned_arclength(path_a: np.ndarray, path_b: np.ndarray) -> Deviation:
    r"""Deviation of two paths compared at equal fractions of their length.

    With ``a(s)``, ``b(s)`` the points at arc-length fraction ``s`` of each path,
    ``max`` is :math:`\max_s \|a(s) - b(s)\|` and ``rms`` is
    :math:`\sqrt{\int_0^1 \|a(s) - b(s)\|^2 ds}` (weighted by length fraction, not by
    sample). Both exact: between the union of the two paths' vertex fractions the
    difference is linear in ``s``. A path of zero length is its point at every ``s``.
    """
    a = merge_repeats(_as_path(path_a, "path_a"))[0]
    b = merge_repeats(_as_path(path_b, "path_b"))[0]
    fa, fb = _fractions(a), _fractions(b)
    s = np.unique(np.r_[fa, fb, 0.0, 1.0])
    return _deviation(s, _interp(s, fa, a) - _interp(s, fb, b))


def _as_times(t, n: int, name: str) -> np.ndarray:
    """``t`` as ``(n,)`` finite, strictly increasing times, else ValueError."""
    t = np.asarray(t, dtype=float)
    if t.shape != (n,):
        raise ValueError(f"{name}: expected shape ({n},) like its path, got {t.shape}")
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0.0):
        raise ValueError(f"{name}: times must be finite and strictly increasing")
    return t


def aligned_time(t_a, path_a: np.ndarray, t_b, path_b: np.ndarray) -> Deviation:
    r"""Deviation of two timed paths compared at equal times, over their common time span.

    Each path is linear in time between its own samples. Over ``[t0, t1]`` = the
    intersection of the two time spans, ``max`` is :math:`\max_t \|a(t) - b(t)\|` and
    ``rms`` :math:`\sqrt{\frac{1}{t_1 - t_0}\int_{t_0}^{t_1} \|a(t) - b(t)\|^2 dt}`
    (time-weighted, not per sample), both exact (the difference is linear between the
    union of the two sample times). Spans meeting at one instant compare that instant.

    Raises
    ------
    ValueError
        Times not strictly increasing or not matching their path, or spans not overlapping.
    """
    pa, pb = _as_path(path_a, "path_a"), _as_path(path_b, "path_b")
    ta, tb = _as_times(t_a, len(pa), "t_a"), _as_times(t_b, len(pb), "t_b")
    t0, t1 = max(ta[0], tb[0]), min(ta[-1], tb[-1])
    if t0 > t1:
        raise ValueError(f"time spans do not overlap: [{ta[0]}, {ta[-1]}] and [{tb[0]}, {tb[-1]}]")
    t = np.r_[t0, ta[(ta > t0) & (ta < t1)], tb[(tb > t0) & (tb < t1)], t1]
    t = np.unique(t)
    return _deviation(t, _interp(t, ta, pa) - _interp(t, tb, pb))


# --- all of them --------------------------------------------------------------------------


def path_metrics(
    t_ref,
    p_ref: np.ndarray,
    t_flown,
    p_flown: np.ndarray,
    *,
    max_spacing: float | None = None,
    atol: float | None = None,
) -> dict[str, float]:
    """Every path metric of a flown path against a reference, in the paths' units.

    Parameters
    ----------
    t_ref, p_ref : (M,) times (strictly increasing), (M, D) positions of the reference.
    t_flown, p_flown : (N,), (N, D) of the flown path.
    max_spacing : :func:`frechet`'s resampling; atol : :func:`hausdorff`'s tolerance.

    Returns
    -------
    dict
        ``cross_track_max``, ``cross_track_rms``: of the flown samples' distances to the
        reference polyline (:func:`distance_to_path`; RMS over samples; one-sided).
        ``hausdorff`` (symmetric), ``hausdorff_flown_to_ref`` (the continuous cross-track
        max), ``hausdorff_ref_to_flown`` (what the flight left out): :func:`hausdorff`.
        ``frechet`` and ``frechet_resolution``: :func:`frechet` (the continuous Fréchet
        distance is within ``frechet_resolution`` below ``frechet``).
        ``aligned_arclength_max``, ``aligned_arclength_rms``: :func:`aligned_arclength`.
        ``aligned_time_max``, ``aligned_time_rms``: :func:`aligned_time` over the common
        time span.
    """
    p_ref, p_flown = _as_path(p_ref, "p_ref"), _as_path(p_flown, "p_flown")
    t_ref = _as_times(t_ref, len(p_ref), "t_ref")
    t_flown = _as_times(t_flown, len(p_flown), "t_flown")
    seg_ref, seg_flown = _Segments(p_ref), _Segments(p_flown)
    cross, cross_seg = seg_ref.nearest(p_flown)  # = distance_to_path(p_flown, p_ref)
    kept = seg_flown.first  # the flown vertices without repeats
    near_flown = (cross[kept], cross_seg[kept])
    h = _hausdorff(seg_flown.vertices, seg_ref.vertices, seg_flown, seg_ref, near_flown,
                   seg_flown.nearest(seg_ref.vertices), atol)  # fmt: skip
    f = frechet(p_ref, p_flown, max_spacing)
    arc = aligned_arclength(p_ref, p_flown)
    timed = aligned_time(t_ref, p_ref, t_flown, p_flown)
    return {
        "cross_track_max": float(cross.max()),
        "cross_track_rms": float(np.sqrt(np.mean(cross**2))),
        "hausdorff": h.distance,
        "hausdorff_flown_to_ref": h.a_to_b,
        "hausdorff_ref_to_flown": h.b_to_a,
        "frechet": f.distance,
        "frechet_resolution": f.resolution,
        "aligned_arclength_max": arc.max,
        "aligned_arclength_rms": arc.rms,
        "aligned_time_max": timed.max,
        "aligned_time_rms": timed.rms,
    }
