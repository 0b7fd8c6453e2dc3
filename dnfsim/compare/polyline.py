"""Paths as polylines: the checked inputs and the arc-length geometry every path metric
shares (pure numpy).

A *path* is a polyline: ``(N, D)`` vertices (``D = 3`` here, any ``D`` works), joined by
straight segments; where times are given, the motion between two samples is taken as
linear in time (the same polyline, traversed at constant speed on each segment).
"""

from __future__ import annotations

import numpy as np

MERGE_RTOL = 1e-9  # merge_repeats(): vertices this close (times 1 + max |coordinate|) are one


def as_path(points, name: str = "path") -> np.ndarray:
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
    point becomes a single vertex. "Repeated" is to rounding: a vertex within
    :data:`MERGE_RTOL` ``(1 + max |coordinate|)`` of arc length after the last one kept is
    merged into it (each is within that distance of it, so every distance to the path
    moves by no more). A vehicle at rest in floating point jitters by ~1e-12 units a
    sample: kept, 28 651 such vertices within 5e-8 units of each other (a kinematic twin
    at rest for 573 s) left the nearest-segment search nothing to prune (each query
    measured them all: 5 min for one run's summary).
    """
    tol = MERGE_RTOL * (1.0 + float(np.abs(path).max(initial=0.0)))
    bins = np.floor(arc_length(path) / tol)
    keep = np.r_[True, bins[1:] != bins[:-1]]
    return path[keep], np.flatnonzero(keep)


def arc_length(path: np.ndarray) -> np.ndarray:
    """(N,) cumulative length along the polyline from its first vertex (``[0]`` for a point)."""
    step = np.diff(path, axis=0)
    seg = np.sqrt(np.einsum("ij,ij->i", step, step))  # no (N, D) temporaries but the step
    return np.r_[0.0, np.cumsum(seg)]


def arc_fractions(path: np.ndarray) -> np.ndarray:
    """Arc-length fraction of each vertex: 0 ... 1 (all 0 for a path of zero length)."""
    s = arc_length(path)
    if s[-1] == 0.0:
        return s
    f = s / s[-1]
    f[-1] = 1.0
    return f


def resample(path: np.ndarray, max_spacing: float) -> np.ndarray:
    """The same polyline with vertices added so that no segment is longer than ``max_spacing``.

    Every original vertex is kept (repeats merged); a segment of length L is cut into
    ``ceil(L / max_spacing)`` equal parts.
    """
    if not max_spacing > 0.0:
        raise ValueError(f"max_spacing: must be > 0, got {max_spacing}")
    path = merge_repeats(as_path(path))[0]
    if len(path) == 1:
        return path
    step = np.diff(path, axis=0)
    parts = np.maximum(np.ceil(np.linalg.norm(step, axis=1) / max_spacing), 1).astype(int)
    seg = np.repeat(np.arange(len(step)), parts)
    k = np.arange(len(seg)) - np.repeat(np.cumsum(parts) - parts, parts)
    return np.r_[path[seg] + (k / parts[seg])[:, None] * step[seg], path[-1:]]


def as_times(t, n: int, name: str) -> np.ndarray:
    """``t`` as ``(n,)`` finite, strictly increasing times, else ValueError."""
    t = np.asarray(t, dtype=float)
    if t.shape != (n,):
        raise ValueError(f"{name}: expected shape ({n},) like its path, got {t.shape}")
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0.0):
        raise ValueError(f"{name}: times must be finite and strictly increasing")
    return t
