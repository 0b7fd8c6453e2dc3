"""The path metrics as they were before the capsule hierarchy
(dnfsim 0.1.0's ``dnfsim.compare``, on scipy.spatial's k-d trees): the references
``benchmarks/bench_compare.py`` times the pure-numpy search against, side
by side. ``before_path_comparison`` is ``path_comparison`` as it was for a run's paths
(fewer than ``CURVE_POINTS`` samples): the k-d tree search, once more for the height below
the reference, and the Fréchet band from the nearest-vertex bound."""

from __future__ import annotations

import importlib

import numpy as np
from scipy.spatial import cKDTree

from dnfsim.compare.aligned import aligned_arclength, aligned_time
from dnfsim.compare.crosstrack import hausdorff_merged
from dnfsim.compare.polyline import arc_length, as_path, merge_repeats, resample
from dnfsim.compare.summary import FRECHET_SAMPLES, positions

frechet_module = importlib.import_module("dnfsim.compare.frechet")  # not the function
MAX_PAIRS = 2_000_000  # the k-d tree search's candidate pairs evaluated at once


class KdTreeSegments:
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


def kdtree_distance_to_path(points: np.ndarray, path: np.ndarray) -> tuple:
    """``distance_to_path`` on k-d trees."""
    segments = KdTreeSegments(np.asarray(path, dtype=float))
    dist, index = segments.nearest(np.asarray(points, dtype=float))
    return dist, segments.first[index]


def kdtree_discrete_frechet(p: np.ndarray, q: np.ndarray) -> float:
    """``discrete_frechet`` as it was: the band from 1.25 times the nearest-vertex bound
    (k-d trees), doubled on failure."""
    ip, iq = frechet_module._fraction_coupling(p, q)
    diff = p[ip] - q[iq]
    upper2 = float(np.einsum("ij,ij->i", diff, diff).max())
    if upper2 == 0.0:
        return 0.0
    upper2 *= 1.0 + 1e-9
    lower = max(
        float(np.linalg.norm(p[0] - q[0])),
        float(np.linalg.norm(p[-1] - q[-1])),
        float(cKDTree(q).query(p)[0].max()),
        float(cKDTree(p).query(q)[0].max()),
    )
    bound2 = (1.25 * lower) ** 2 if lower > 0.0 else upper2 / 256.0
    while True:
        bound2 = min(bound2, upper2)
        end2 = frechet_module._banded_frechet2(p, q, bound2)
        if end2 is not None:
            return float(np.sqrt(end2))
        bound2 *= 4.0


def kdtree_frechet(path_a: np.ndarray, path_b: np.ndarray, max_spacing: float) -> float:
    """``frechet(...).distance`` as it was."""
    a = merge_repeats(as_path(path_a))[0]
    b = merge_repeats(as_path(path_b))[0]
    return kdtree_discrete_frechet(resample(a, max_spacing), resample(b, max_spacing))


def before_path_comparison(reference, flown) -> dict:
    """The path metrics of ``path_comparison`` (units, no metres) as they were computed."""
    p_ref, p_flown = positions(reference), positions(flown)
    length = max(float(arc_length(p_ref)[-1]), float(arc_length(p_flown)[-1]), 1e-9)
    seg_ref, seg_flown = KdTreeSegments(p_ref), KdTreeSegments(p_flown)
    cross, cross_seg = seg_ref.nearest(p_flown)
    kept = seg_flown.first
    h = hausdorff_merged(seg_flown.vertices, seg_ref.vertices, seg_flown, seg_ref,
                         (cross[kept], cross_seg[kept]), seg_flown.nearest(seg_ref.vertices),
                         None)  # fmt: skip
    f = kdtree_frechet(p_ref, p_flown, length / FRECHET_SAMPLES)
    arc = aligned_arclength(p_ref, p_flown)
    timed = aligned_time(reference.t, p_ref, flown.t, p_flown)
    _, nearest = kdtree_distance_to_path(p_flown, p_ref)  # the height below: a second search
    below = p_flown[:, 2] - p_ref[nearest, 2]
    return {
        "cross_track_max": float(cross.max()),
        "cross_track_rms": float(np.sqrt(np.mean(cross**2))),
        "hausdorff": h.distance,
        "frechet": f,
        "aligned_arclength_max": arc.max,
        "aligned_time_max": timed.max,
        "max_below_reference": float(max(below.max(), 0.0)),
    }
