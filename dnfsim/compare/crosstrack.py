"""The order-blind distances between two paths (pure numpy), in the paths' own units:
the cross-track distance of each sample to the nearest point of a polyline
(:func:`distance_to_path`) and the symmetric Hausdorff distance of two polylines
(:func:`hausdorff`, every point of each within it of the other, to a stated tolerance).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from dnfsim.compare.polyline import as_path, merge_repeats

MAX_PAIRS = 65_536  # candidate (point, node) pairs held at once (~40 bytes each)
DISTANCE_BATCH = 8_192  # of them measured at once (~170 bytes each)
BRANCHING = 8  # children of each node of the segment hierarchy
HAUSDORFF_RTOL = 1e-9  # default tolerance of hausdorff(): this times the paths' extent
MAX_HALVINGS = 200  # hausdorff(): bound on the refinement rounds (each halves the segments)


# --- nearest points on a polyline ---------------------------------------------------------


def _norm(x: np.ndarray) -> np.ndarray:
    """Euclidean norm of each row."""
    return np.sqrt(np.einsum("ij,ij->i", x, x))


def _to_segments(x: np.ndarray, a: np.ndarray, ab: np.ndarray, ab2: np.ndarray) -> np.ndarray:
    """Distance of each ``x[i]`` to the segment from ``a[i]`` to ``a[i] + ab[i]`` (``ab2[i]``
    its squared length, > 0)."""
    s = np.clip(np.einsum("ij,ij->i", x - a, ab) / ab2, 0.0, 1.0)
    return _norm(x - (a + s[:, None] * ab))


def _pair_distances(p, rows, a, ab, ab2, items) -> np.ndarray:
    """:func:`_to_segments` of points ``p[rows]`` and segments ``items`` (of ``a``, ``ab``,
    ``ab2``), :data:`DISTANCE_BATCH` pairs at a time (their temporaries bounded)."""
    d = np.empty(len(rows))
    for lo in range(0, len(rows), DISTANCE_BATCH):
        r, c = rows[lo : lo + DISTANCE_BATCH], items[lo : lo + DISTANCE_BATCH]
        d[lo : lo + DISTANCE_BATCH] = _to_segments(p[r], a[c], ab[c], ab2[c])
    return d


def _group_starts(rows: np.ndarray) -> np.ndarray:
    """Where each run of equal values of the sorted ``rows`` starts."""
    return np.flatnonzero(np.r_[True, rows[1:] != rows[:-1]])


class Segments:
    """A hierarchy of capsules over a polyline's segments (or its vertices), for exact
    point-to-polyline (point-to-vertex) distances, pure numpy.

    Built once per polyline (repeated vertices merged), queried by :meth:`nearest` any
    number of times. A polyline of one vertex is one segment of zero length. With
    ``vertices=True`` the items searched are the vertices alone (zero-length segments).
    A node of level 0 holds :data:`BRANCHING` consecutive items, a node of level ``k`` the
    items of ``BRANCHING`` consecutive nodes of level ``k - 1``, up to one node for the
    whole polyline. Each node is the chord from the first to the last vertex of its run
    and the largest distance ``h`` of the run's vertices from it: the run lies within ``h``
    of the chord (in the capsule, which is convex) and the chord within ``h`` of the run
    (the run's projection onto the chord covers it), so a point x at distance ``c`` from
    the chord is between ``c - h`` and ``c + h`` from the run (``c + h + g`` from its
    vertices, ``g`` half its longest segment). Consecutive segments of a smooth path lie
    near their chord: ``h`` is small.
    """

    def __init__(self, path: np.ndarray, vertices: bool = False):
        self.vertices, self.first = merge_repeats(path)
        v = self.vertices
        if len(v) > 1 and not vertices:
            self.a, self.ab = v[:-1], v[1:] - v[:-1]
        else:
            self.a, self.ab = v, np.zeros_like(v)
        self.ab2 = np.maximum(np.einsum("ij,ij->i", self.ab, self.ab), 1e-300)
        half_step = np.r_[0.5 * _norm(np.diff(v, axis=0)), 0.0]  # g of each vertex's segment
        # what rounding may move a distance by: each capsule is widened by it
        slack = 1e-9 * (1.0 + float(np.abs(v).max()))
        # (chord starts, chord vectors, their |.|^2, lower and upper bound widths) per
        # level, leaves first
        self.levels: list[tuple] = []
        span = BRANCHING
        while True:
            start = np.arange(0, len(self.a), span)  # node g: vertices start[g] .. end[g]
            end = np.minimum(start + span - int(vertices), len(v) - 1)
            a, ab = v[start], v[end] - v[start]
            ab2 = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
            node = np.minimum(np.arange(len(v)) // span, len(start) - 1)
            h = np.maximum.reduceat(_to_segments(v, a[node], ab[node], ab2[node]), start) + slack
            g = np.maximum.reduceat(half_step, start) if vertices else 0.0
            self.levels.append((a, ab, ab2, h, h + g))
            if len(start) == 1:
                break
            span *= BRANCHING

    def nearest(self, points: np.ndarray, chunk: int = 1024) -> tuple[np.ndarray, np.ndarray]:
        """Distance of each point to the polyline and the index of its nearest segment
        (of the merged vertices; the first one at the minimum), or with ``vertices=True``
        to the nearest vertex and its index."""
        dist = np.empty(len(points))
        index = np.empty(len(points), dtype=int)
        todo = [(lo, min(lo + chunk, len(points))) for lo in range(0, len(points), chunk)]
        while todo:
            lo, hi = todo.pop()
            found = self._nearest_chunk(points[lo:hi])
            if found is None:  # too many candidates at once: halve the chunk
                todo += [(lo, (lo + hi) // 2), ((lo + hi) // 2, hi)]
            else:
                dist[lo:hi], index[lo:hi] = found
        return dist, index

    def distance_to_segments(self, points: np.ndarray, segments: np.ndarray) -> np.ndarray:
        """Distance of ``points[i]`` to segment ``segments[i]`` (exact)."""
        return _to_segments(points, self.a[segments], self.ab[segments], self.ab2[segments])

    def _nearest_chunk(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """:meth:`nearest` for one chunk of points; ``None`` if the chunk (of more than one
        point) has more than :data:`MAX_PAIRS` candidates at some level.

        Down the hierarchy from its root, (point, node) pairs grouped by point: a node
        whose lower bound (chord distance - h) exceeds the point's smallest upper bound
        (chord distance + h, + g for vertices) cannot hold the nearest item and is dropped,
        the others are replaced by their children. The items left are measured exactly.
        """
        rows = np.arange(len(p))
        nodes = np.zeros(len(p), dtype=int)
        upper = np.full(len(p), np.inf)
        children = [len(self.a)] + [len(level[0]) for level in self.levels[:-1]]
        levels = zip(self.levels[::-1], children[::-1], strict=True)
        for (a, ab, ab2, h_lower, h_upper), below in levels:
            d = _pair_distances(p, rows, a, ab, ab2, nodes)
            upper = np.minimum(upper, np.minimum.reduceat(d + h_upper[nodes], _group_starts(rows)))
            kept = d - h_lower[nodes] <= upper[rows] * (1.0 + 1e-12)
            if np.count_nonzero(kept) * BRANCHING > MAX_PAIRS and len(p) > 1:
                return None
            child = nodes[kept, None] * BRANCHING + np.arange(BRANCHING)
            exists = child < below
            rows, nodes = np.broadcast_to(rows[kept, None], child.shape)[exists], child[exists]
        d = _pair_distances(p, rows, self.a, self.ab, self.ab2, nodes)
        starts = _group_starts(rows)
        best = np.minimum.reduceat(d, starts)
        tie = d == best[rows]  # the lowest segment index among those at the minimum
        return best, np.minimum.reduceat(np.where(tie, nodes, len(self.a)), starts)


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
    Exact, without testing every segment: a run of consecutive segments whose vertices
    lie within h of the chord joining its ends is between ``c - h`` and ``c + h`` from a
    point at distance c from the chord; so a run whose lower bound exceeds the smallest
    upper bound cannot hold the nearest segment. A hierarchy of such runs
    (:class:`Segments`: 8, 64, 512, ... segments) is descended from the whole polyline
    down to the segments that can be the nearest, which are measured exactly. Repeated
    vertices (a vehicle at rest) are merged first; the index returned is then the first
    of the repeats.
    """
    segments = Segments(np.asarray(path, dtype=float))
    dist, index = segments.nearest(np.asarray(points, dtype=float), chunk)
    return dist, segments.first[index]


# --- Hausdorff ----------------------------------------------------------------------------


def _segment_bounds(seg_a, seg_b, da, db, ta, tb, dst: Segments) -> np.ndarray:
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


def _directed_hausdorff(src: np.ndarray, nearest: tuple, dst: Segments, atol: float):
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
    a = merge_repeats(as_path(path_a, "path_a"))[0]
    b = merge_repeats(as_path(path_b, "path_b"))[0]
    seg_a, seg_b = Segments(a), Segments(b)
    return hausdorff_merged(a, b, seg_a, seg_b, seg_b.nearest(a), seg_a.nearest(b), atol)


def hausdorff_merged(a, b, seg_a, seg_b, near_a, near_b, atol: float | None) -> HausdorffResult:
    """:func:`hausdorff` of merged paths with their segment indexes and vertex distances."""
    if atol is None:
        both = np.r_[a, b]
        atol = HAUSDORFF_RTOL * max(float(np.linalg.norm(both.max(0) - both.min(0))), 1e-300)
    if not atol > 0.0:
        raise ValueError(f"atol: must be > 0, got {atol}")
    ab, ab_upper = _directed_hausdorff(a, near_a, seg_b, atol)
    ba, ba_upper = _directed_hausdorff(b, near_b, seg_a, atol)
    return HausdorffResult(max(ab, ba), ab, ba, max(ab_upper - ab, ba_upper - ba))
