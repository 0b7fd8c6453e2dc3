"""Distances between two paths, in the paths' own units: all of them at once
(:func:`path_metrics`, :func:`nearest_and_path_metrics`).

A *path* is a polyline (:mod:`dnfsim.compare.polyline`). The metrics, from the weakest to
the strictest notion of "the same path":

* :func:`~dnfsim.compare.crosstrack.distance_to_path` (cross-track): each flown *sample*
  to the nearest point of the reference polyline. One-sided and order-blind: a loop near
  the reference is cheap, and parts of the reference the flight skipped cost nothing.
* :func:`~dnfsim.compare.crosstrack.hausdorff`: the symmetric Hausdorff distance of the two
  polylines (every point of each within it of the other), to a stated absolute tolerance.
  Order-blind.
* :func:`~dnfsim.compare.frechet.frechet`: the Fréchet distance (the shortest leash for two
  walkers going forward along the two paths), computed as the discrete Fréchet distance of
  both paths resampled by arc length; it is an upper bound of the continuous one, at most
  ``resolution`` above.
* :func:`~dnfsim.compare.aligned.aligned_arclength`: the points at equal fractions of each
  path's length compared.
* :func:`~dnfsim.compare.aligned.aligned_time`: the positions at equal times compared
  (speed matters).
"""

from __future__ import annotations

import numpy as np

from dnfsim.compare.aligned import aligned_arclength, aligned_time
from dnfsim.compare.crosstrack import Segments, hausdorff_merged
from dnfsim.compare.frechet import frechet
from dnfsim.compare.polyline import as_path, as_times


def nearest_and_path_metrics(
    t_ref,
    p_ref: np.ndarray,
    t_flown,
    p_flown: np.ndarray,
    *,
    max_spacing: float | None = None,
    atol: float | None = None,
) -> tuple[dict[str, float], np.ndarray]:
    """Every path metric of a flown path against a reference, in the paths' units, and
    the nearest reference segment of each flown sample (:func:`path_metrics` beside the
    index of :func:`distance_to_path`, from the same search).

    Parameters
    ----------
    t_ref, p_ref : (M,) times (strictly increasing), (M, D) positions of the reference.
    t_flown, p_flown : (N,), (N, D) of the flown path.
    max_spacing : :func:`frechet`'s resampling; atol : :func:`hausdorff`'s tolerance.

    Returns
    -------
    metrics : dict
        ``cross_track_max``, ``cross_track_rms``: of the flown samples' distances to the
        reference polyline (:func:`distance_to_path`; RMS over samples; one-sided).
        ``hausdorff`` (symmetric), ``hausdorff_flown_to_ref`` (the continuous cross-track
        max), ``hausdorff_ref_to_flown`` (what the flight left out): :func:`hausdorff`.
        ``frechet`` and ``frechet_resolution``: :func:`frechet` (the continuous Fréchet
        distance is within ``frechet_resolution`` below ``frechet``).
        ``aligned_arclength_max``, ``aligned_arclength_rms``: :func:`aligned_arclength`.
        ``aligned_time_max``, ``aligned_time_rms``: :func:`aligned_time` over the common
        time span.
    nearest : (N,) index into ``p_ref`` of the start of each flown sample's nearest segment.
    """
    p_ref, p_flown = as_path(p_ref, "p_ref"), as_path(p_flown, "p_flown")
    t_ref = as_times(t_ref, len(p_ref), "t_ref")
    t_flown = as_times(t_flown, len(p_flown), "t_flown")
    seg_ref, seg_flown = Segments(p_ref), Segments(p_flown)
    cross, cross_seg = seg_ref.nearest(p_flown)  # = distance_to_path(p_flown, p_ref)
    kept = seg_flown.first  # the flown vertices without repeats
    near_flown = (cross[kept], cross_seg[kept])
    h = hausdorff_merged(seg_flown.vertices, seg_ref.vertices, seg_flown, seg_ref, near_flown,
                   seg_flown.nearest(seg_ref.vertices), atol)  # fmt: skip
    f = frechet(p_ref, p_flown, max_spacing)
    arc = aligned_arclength(p_ref, p_flown)
    timed = aligned_time(t_ref, p_ref, t_flown, p_flown)
    metrics = {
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
    return metrics, seg_ref.first[cross_seg]


def path_metrics(
    t_ref,
    p_ref: np.ndarray,
    t_flown,
    p_flown: np.ndarray,
    *,
    max_spacing: float | None = None,
    atol: float | None = None,
) -> dict[str, float]:
    """Every path metric of a flown path against a reference, in the paths' units:
    :func:`nearest_and_path_metrics` without the nearest segments."""
    return nearest_and_path_metrics(t_ref, p_ref, t_flown, p_flown, max_spacing=max_spacing,
                                    atol=atol)[0]  # fmt: skip
