"""Distances between paths (pure numpy): a flown path against a reference polyline."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

MAX_PAIRS = 2_000_000  # candidate (point, segment) pairs evaluated at once


def distance_to_path(points: np.ndarray, path: np.ndarray, chunk: int = 1024) -> tuple:
    """For each point, the distance to a polyline and the index of its nearest segment start.

    Parameters
    ----------
    points : (N, 3); path : (M, 3) with M >= 1.

    Exact, without testing every segment: a segment of length L is at least (its
    midpoint's distance - L / 2) away, and the nearest midpoint is an upper bound d of the
    distance; so only segments with a midpoint within d + L / 2 can be the nearest. k-d
    trees of the midpoints, one per class of segment lengths (a factor 4 apart), find them.
    Repeated vertices (a vehicle at rest) are merged first; the index returned is then
    the first of the repeats.
    """
    keep = np.r_[True, np.any(path[1:] != path[:-1], axis=1)]
    first = np.flatnonzero(keep)  # original index of each merged vertex
    path = path[keep]
    if len(path) > 1:
        a, ab = path[:-1], path[1:] - path[:-1]
    else:
        a, ab = path, np.zeros_like(path)
    ab2 = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
    length = np.sqrt(ab2)
    size_class = np.floor(np.log(length / length.max()) / np.log(4.0)).clip(-12, 0)
    classes = []  # (tree of the midpoints, their segment indices, half the longest)
    for c in np.unique(size_class):
        members = np.flatnonzero(size_class == c)
        mid = a[members] + 0.5 * ab[members]
        classes.append((cKDTree(mid), members, 0.5 * float(length[members].max())))
    dist = np.empty(len(points))
    index = np.empty(len(points), dtype=int)
    for lo in range(0, len(points), chunk):
        hi = min(lo + chunk, len(points))
        dist[lo:hi], index[lo:hi] = _nearest_segments(points[lo:hi], classes, a, ab, ab2)
    return dist, first[index]


def _nearest_segments(p, classes, a, ab, ab2) -> tuple[np.ndarray, np.ndarray]:
    """:func:`distance_to_path` for one chunk of points (split further if it has too many
    candidate segments)."""
    bound = np.min([tree.query(p)[0] for tree, _, _ in classes], axis=0) * (1.0 + 1e-12)
    reach = [bound + half + 1e-12 for _, _, half in classes]  # 1e-12: rounding
    counts = [tree.query_ball_point(p, r, return_length=True) for (tree, _, _), r in
              zip(classes, reach, strict=True)]  # fmt: skip
    if len(p) > 1 and int(np.sum(counts)) > MAX_PAIRS:
        mid = len(p) // 2
        d_lo, i_lo = _nearest_segments(p[:mid], classes, a, ab, ab2)
        d_hi, i_hi = _nearest_segments(p[mid:], classes, a, ab, ab2)
        return np.r_[d_lo, d_hi], np.r_[i_lo, i_hi]
    n_seg = len(a)
    keys = [
        np.repeat(np.arange(len(p)), n) * n_seg
        + members[np.concatenate(tree.query_ball_point(p, r)).astype(int)]
        for (tree, members, _), r, n in zip(classes, reach, counts, strict=True)
    ]
    rows, cols = np.divmod(np.unique(np.concatenate(keys)), n_seg)  # row-major, in order
    s = np.clip(np.einsum("ij,ij->i", p[rows] - a[cols], ab[cols]) / ab2[cols], 0.0, 1.0)
    d = np.linalg.norm(p[rows] - (a[cols] + s[:, None] * ab[cols]), axis=1)
    starts = np.flatnonzero(np.r_[True, rows[1:] != rows[:-1]])
    best = np.minimum.reduceat(d, starts)
    at_best = np.flatnonzero(d == np.repeat(best, np.diff(np.r_[starts, len(d)])))
    _, first = np.unique(rows[at_best], return_index=True)  # the first segment at the minimum
    return best, cols[at_best[first]]
