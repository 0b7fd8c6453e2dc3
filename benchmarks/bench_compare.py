"""Cost of the comparison's path metrics (``dnfsim.compare``), with references.

Two cases:

* ``paper``: the c172p flight of scenarios/paper.toml (20 Hz, about 5000 samples) against
  its kinematic twin (50 Hz, about 3700 samples);
* ``long``: two 30 000-sample paths (600 s at 50 Hz): a smooth winding reference and a
  flown path lagging it in time, a few units off to the side, with sample noise.

For each, side by side in one run (best of several repeats, interleaved):

* cross-track: the capsule hierarchy (``distance_to_path``, pure numpy) against the k-d
  tree search it replaced (``compare_references.py``, scipy.spatial) and testing every
  segment (numpy, in chunks of points; on an evenly spaced ninth of the flown samples for
  ``long``); all must give the same distances;
* Fréchet: ``frechet`` (the band from the nearest-vertex bound, its vertices from the
  capsule search) against the same band with the k-d trees as before
  (``compare_references.py``) and the same programme
  over every cell of the grid (once for ``long``); all must agree;
* Hausdorff (continuous, ``hausdorff``) beside its vertex-only lower bound;
* the arc-length and time aligned deviations, and ``path_metrics`` (all of them at once);
* for ``paper``, what one ``dnfsim run`` pays: ``path_comparison`` against its former
  computation (``before_path_comparison``: k-d trees, a second search for the height below,
  the band), and the two summaries the comparison no longer computes again.

The last line is one JSON object of the figures.
"""

import json
import math
import time
from pathlib import Path

import numpy as np
from compare_references import before_path_comparison, kdtree_distance_to_path, kdtree_frechet

import nav
from dnfsim.compare.aligned import aligned_arclength, aligned_time
from dnfsim.compare.crosstrack import distance_to_path, hausdorff
from dnfsim.compare.frechet import frechet
from dnfsim.compare.paths import path_metrics
from dnfsim.compare.polyline import resample
from dnfsim.compare.summary import path_comparison
from fdm_bridge import load_profile
from fdm_bridge.flight import fly

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "paper.toml"
REPEATS = 3
SEED = 11
LONG_SAMPLES = 30_000
CROSS_TRACK_PAIRS = 1e8  # (point, segment) pairs the every-segment reference tests


def every_segment(points: np.ndarray, path: np.ndarray, chunk: int = 256) -> np.ndarray:
    """Distance of each point to the polyline, testing every segment."""
    a, ab = path[:-1], path[1:] - path[:-1]
    ab2 = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
    out = np.empty(len(points))
    for lo in range(0, len(points), chunk):
        p = points[lo : lo + chunk, None, :]
        s = np.clip(np.einsum("nmj,mj->nm", p - a[None], ab) / ab2[None], 0.0, 1.0)
        out[lo : lo + chunk] = np.linalg.norm(p - (a[None] + s[..., None] * ab[None]), axis=2).min(
            1
        )
    return out


def every_cell_frechet(p: np.ndarray, q: np.ndarray) -> float:
    """Discrete Fréchet distance by the anti-diagonal programme over every cell."""
    n, m = len(p), len(q)
    qr = q[::-1]
    prev2 = np.full(n + 1, np.inf)
    prev1 = np.full(n + 1, np.inf)
    prev1[1] = np.sum((p[0] - q[0]) ** 2)
    for k in range(1, n + m - 1):
        a, b = max(0, k - m + 1), min(k, n - 1)
        cur = np.full(n + 1, np.inf)
        e = p[a : b + 1] - qr[m - 1 - k + a : m - k + b]
        best = np.minimum(np.minimum(prev1[a + 1 : b + 2], prev1[a : b + 1]), prev2[a : b + 1])
        cur[a + 1 : b + 2] = np.maximum(best, np.einsum("ij,ij->i", e, e))
        prev2, prev1 = prev1, cur
    return float(np.sqrt(prev1[n]))


def timed(fn) -> tuple[float, object]:
    start = time.perf_counter()
    value = fn()
    return time.perf_counter() - start, value


def best_of(fns: dict, repeats: int) -> tuple[dict, dict]:
    """Best wall time and last value of each function, the functions interleaved."""
    best = dict.fromkeys(fns, math.inf)
    values = {}
    for _ in range(repeats):
        for name, fn in fns.items():
            elapsed, values[name] = timed(fn)
            best[name] = min(best[name], elapsed)
    return best, values


def long_paths(rng: np.random.Generator) -> tuple:
    """A smooth 30 000-sample reference and a flown path lagging and beside it."""
    t = np.arange(LONG_SAMPLES) / 50.0

    def ref_at(s):
        return np.c_[
            120.0 * np.sin(0.011 * s) + 0.25 * s,
            90.0 * np.sin(0.017 * s + 0.4),
            15.0 * np.sin(0.031 * s),
        ]

    lag = 2.0 + 3.0 * np.sin(0.01 * t) ** 2
    side = np.c_[np.zeros_like(t), 4.0 * np.sin(0.05 * t), 1.5 * np.cos(0.07 * t)]
    flown = ref_at(t - lag) + side + rng.normal(0.0, 0.05, (len(t), 3))
    return t, ref_at(t), t, flown


def bench(name: str, t_ref, p_ref, t_flown, p_flown, full_reference_repeats: int) -> dict:
    n_ref, n_flown = len(p_ref), len(p_flown)
    # cross-track against every segment (on a subset of the flown samples where that
    # would take minutes)
    step = max(1, round(n_ref * n_flown / CROSS_TRACK_PAIRS))
    sub = p_flown[::step]
    times, values = best_of(
        {"capsules": lambda: distance_to_path(sub, p_ref)[0],
         "tree": lambda: kdtree_distance_to_path(sub, p_ref)[0],
         "every_segment": lambda: every_segment(sub, p_ref)},
        REPEATS if step == 1 else 1,
    )  # fmt: skip
    cross_diff = max(float(np.max(np.abs(values[k] - values["every_segment"])))
                     for k in ("capsules", "tree"))  # fmt: skip
    if cross_diff > 1e-9:
        raise RuntimeError(f"{name}: the cross-track searches differ by {cross_diff}")
    # Fréchet: as now, as before, and the programme over every cell, on the same paths
    spacing = max(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)) for p in (p_ref, p_flown))
    f_times, f_values = best_of(
        {"frechet": lambda: frechet(p_ref, p_flown),
         "before": lambda: kdtree_frechet(p_ref, p_flown, spacing / 10_000)},
        REPEATS,
    )  # fmt: skip
    result = f_values["frechet"]
    ra, rb = resample(p_ref, spacing / 10_000), resample(p_flown, spacing / 10_000)
    assert (len(ra), len(rb)) == result.samples
    full_times, full_values = best_of(
        {"every_cell": lambda: every_cell_frechet(ra, rb)}, full_reference_repeats
    )
    frechet_diff = max(abs(full_values["every_cell"] - v)
                       for v in (result.distance, f_values["before"]))  # fmt: skip
    if frechet_diff > 1e-9 * full_values["every_cell"]:
        raise RuntimeError(f"{name}: the Fréchet programmes differ by {frechet_diff}")
    # the rest
    m_times, m_values = best_of(
        {
            "hausdorff": lambda: hausdorff(p_flown, p_ref),
            "vertex_hausdorff": lambda: max(
                distance_to_path(p_flown, p_ref)[0].max(), distance_to_path(p_ref, p_flown)[0].max()
            ),
            "aligned_arclength": lambda: aligned_arclength(p_ref, p_flown),
            "aligned_time": lambda: aligned_time(t_ref, p_ref, t_flown, p_flown),
            "path_metrics": lambda: path_metrics(t_ref, p_ref, t_flown, p_flown),
        },
        REPEATS,
    )
    h = m_values["hausdorff"]
    figures = {
        "case": name,
        "ref_samples": n_ref,
        "flown_samples": n_flown,
        "cross_track_compared_samples": len(sub),
        "cross_track_s": times["capsules"],
        "cross_track_tree_s": times["tree"],
        "cross_track_every_segment_s": times["every_segment"],
        "cross_track_speedup": times["every_segment"] / times["capsules"],
        "cross_track_vs_tree": times["tree"] / times["capsules"],
        "cross_track_max_difference": cross_diff,
        "frechet_s": f_times["frechet"],
        "frechet_before_s": f_times["before"],
        "frechet_vs_before": f_times["before"] / f_times["frechet"],
        "frechet_every_cell_s": full_times["every_cell"],
        "frechet_speedup": full_times["every_cell"] / f_times["frechet"],
        "frechet_samples": list(result.samples),
        "frechet_max_difference": frechet_diff,
        "hausdorff_s": m_times["hausdorff"],
        "vertex_hausdorff_s": m_times["vertex_hausdorff"],
        "hausdorff_minus_vertex_only": h.distance - m_values["vertex_hausdorff"],
        "aligned_arclength_s": m_times["aligned_arclength"],
        "aligned_time_s": m_times["aligned_time"],
        "path_metrics_s": m_times["path_metrics"],
        "metrics": m_values["path_metrics"],
    }
    print(
        f"{name}: {n_flown} flown samples against a {n_ref}-sample reference\n"
        f"  cross-track  capsules {times['capsules'] * 1e3:8.1f} ms, k-d tree (before) "
        f"{times['tree'] * 1e3:8.1f} ms: {figures['cross_track_vs_tree']:.2f} x; every segment "
        f"{times['every_segment'] * 1e3:8.1f} ms: {figures['cross_track_speedup']:.1f} x "
        f"(on {len(sub)} flown samples, max difference {cross_diff:.1e})\n"
        f"  Fréchet      {f_times['frechet'] * 1e3:8.1f} ms, before {f_times['before'] * 1e3:8.1f} "
        f"ms: {figures['frechet_vs_before']:.2f} x; every cell "
        f"{full_times['every_cell'] * 1e3:8.1f} ms: {figures['frechet_speedup']:.1f} x "
        f"({result.samples[0]} x {result.samples[1]} resampled, difference {frechet_diff:.1e})\n"
        f"  Hausdorff    {m_times['hausdorff'] * 1e3:8.1f} ms (vertex-only lower bound "
        f"{m_times['vertex_hausdorff'] * 1e3:.1f} ms, {figures['hausdorff_minus_vertex_only']:.2e}"
        f" below)\n"
        f"  aligned      arc length {m_times['aligned_arclength'] * 1e3:.1f} ms, time "
        f"{m_times['aligned_time'] * 1e3:.1f} ms\n"
        f"  path_metrics {m_times['path_metrics'] * 1e3:8.1f} ms: "
        + ", ".join(f"{k} {v:.3f}" for k, v in m_values["path_metrics"].items())
    )
    return figures


def bench_run(kin, flight) -> dict:
    """What one ``dnfsim run`` of the paper's scenario pays for its comparison, now and before."""
    mpu = flight.metres_per_unit
    times, values = best_of(
        {"path_comparison": lambda: path_comparison(kin, flight, mpu),
         "before": lambda: before_path_comparison(kin, flight),
         "summaries": lambda: (kin.summary(), flight.summary())},
        REPEATS,
    )  # fmt: skip
    now, before = values["path_comparison"], values["before"]
    moved = {k: abs(now[k] - v) for k, v in before.items()}
    if max(moved.values()) > 1e-9 * max(1.0, max(abs(v) for v in before.values())):
        raise RuntimeError(f"path_comparison moved: {moved}")
    figures = {
        "path_comparison_s": times["path_comparison"],
        "path_comparison_before_s": times["before"],
        "path_comparison_vs_before": times["before"] / times["path_comparison"],
        "summaries_no_longer_repeated_s": times["summaries"],
        "largest_change": max(moved.values()),
    }
    print(
        f"one run (paper, c172p): path_comparison {times['path_comparison'] * 1e3:.0f} ms, "
        f"before {times['before'] * 1e3:.0f} ms: {figures['path_comparison_vs_before']:.2f} x "
        f"(largest change {figures['largest_change']:.1e}); the two summaries computed once "
        f"instead of twice: {times['summaries'] * 1e3:.0f} ms saved"
    )
    return figures


def main() -> None:
    scenario = nav.load_scenario(SCENARIO)
    flight = fly(scenario, load_profile("c172p"))
    kin = nav.simulate(scenario)
    rng = np.random.default_rng(SEED)
    run = bench_run(kin, flight)
    results = [
        bench("paper", kin.t, kin.state[:, :3], flight.t, flight.p_units, REPEATS),
        bench("long", *long_paths(rng), 1),
    ]
    print(json.dumps({"compare_benchmark": results, "one_run": run}))


if __name__ == "__main__":
    main()
