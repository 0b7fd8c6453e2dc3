"""Cost of the comparison's cross-track distance (``dnfsim.compare.distance_to_path``).

Side by side in one run, best of several repeats: the k-d tree search against testing
every segment of the kinematic path (numpy, in chunks of points), on

* ``paper``: the c172p flight of scenarios/paper.toml against its kinematic twin;
* ``long``: 12 000 points (a 600 s flight at 20 Hz) near a 30 000-sample random walk (a
  600 s kinematic run at 50 Hz).

Both must give the same distances. The last line is one JSON object of the figures.
"""

import json
import math
import time
from pathlib import Path

import numpy as np

import nav
from dnfsim.compare import distance_to_path
from fdm_bridge import load_profile
from fdm_bridge.flight import fly

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "paper.toml"
REPEATS = 3
SEED = 11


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


def best_of(fn, repeats: int = REPEATS) -> tuple[float, object]:
    best, value = math.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        value = fn()
        best = min(best, time.perf_counter() - t0)
    return best, value


def bench(name: str, points: np.ndarray, path: np.ndarray) -> dict:
    tree_s, (d_tree, _) = best_of(lambda: distance_to_path(points, path))
    # the reference once where it takes seconds
    brute_s, d_brute = best_of(
        lambda: every_segment(points, path), 1 if len(path) > 10**4 else REPEATS
    )
    agree = float(np.max(np.abs(d_tree - d_brute)))
    if agree > 1e-9:
        raise RuntimeError(f"{name}: the two searches differ by {agree}")
    print(
        f"{name:6s} {len(points):6d} points, {len(path):6d}-sample path: k-d tree "
        f"{tree_s * 1e3:8.1f} ms, every segment {brute_s * 1e3:8.1f} ms, "
        f"speed-up {brute_s / tree_s:6.1f} x (max difference {agree:.1e})"
    )
    return {
        "case": name,
        "points": len(points),
        "path_samples": len(path),
        "tree_s": tree_s,
        "every_segment_s": brute_s,
        "speedup": brute_s / tree_s,
        "max_difference": agree,
    }


def main() -> None:
    scenario = nav.load_scenario(SCENARIO)
    flight = fly(scenario, load_profile("c172p"))
    kin = nav.simulate(scenario)
    rng = np.random.default_rng(SEED)
    walk = np.cumsum(rng.normal(0.0, 0.3, (30_000, 3)), axis=0)
    near = walk[rng.integers(0, len(walk), 12_000)] + rng.normal(0.0, 5.0, (12_000, 3))
    results = [bench("paper", flight.p_units, kin.state[:, :3]), bench("long", near, walk)]
    print(json.dumps({"compare_benchmark": results}))


if __name__ == "__main__":
    main()
