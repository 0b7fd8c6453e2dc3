"""Batch throughput (runs/s) with 1 and 2 workers, and the batch machinery's overhead.

For each family (kinematic; c172p when ``jsbsim:c172p`` runs, else reported skipped):

* ``thr1``, ``thr2``: runs per second of :func:`dnfsim.batch.run_batch` (no logs, no
  report) with 1 and 2 local workers, end to end (generation, pool start, result files);
* ``efficiency = thr2 / (2 thr1)``;
* ``overhead = (t_batch_1worker - t_direct) / t_direct`` with ``t_direct`` the time of
  :func:`dnfsim.runner.run_case` called in a loop on the same cases' scenario files.

Best of ``--repeat`` runs. Prints a table; the last line is one JSON object.

    python benchmarks/bench_batch.py [--count 60] [--repeat 2]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import nav
from dnfsim.batch import run_batch
from dnfsim.runner import run_case

BASE = Path(__file__).resolve().parents[1] / "scenarios" / "batch" / "base.toml"
FAMILY = """
name = "bench-{label}"
seed = 5
models = ["{model}"]

[generator]
count = {count}
base = "{base}"
obstacles = [3, 8]
obstacle_radius = [5.0, 20.0]
min_gap = 5.0
start_min_distance = 60.0
start_region = {{ x = [-140.0, -20.0], y = [-100.0, 100.0], z = [-20.0, 20.0] }}
attitude_deg = {{ bank = 0.0, elevation = 0.0, azimuth = [-60.0, 60.0] }}
"""


def _timed_batch(batch: Path, out: Path, workers: int) -> float:
    start = time.perf_counter()
    summary = run_batch(batch, out, workers=workers, logs=False, progress=False, report=False)
    elapsed = time.perf_counter() - start
    if summary.ran != summary.total:
        raise RuntimeError(f"batch ran {summary.ran} of {summary.total} runs")
    return elapsed


def _timed_direct(out: Path, model: str, folder: Path) -> float:
    scenarios = [nav.load_scenario(p) for p in sorted(out.glob("cases/*/scenario.toml"))]
    start = time.perf_counter()
    for i, scenario in enumerate(scenarios):
        run_case(scenario, model, folder / f"{i:04d}", log=False)
    return time.perf_counter() - start


def bench_family(label: str, model: str, count: int, repeat: int, tmp: Path) -> dict:
    """Throughputs, efficiency and overhead of one family (best of ``repeat``)."""
    batch = tmp / f"{label}.toml"
    batch.write_text(FAMILY.format(label=label, model=model, count=count, base=BASE))
    times: dict[str, list[float]] = {"batch1": [], "batch2": [], "direct": []}
    for r in range(repeat):
        times["batch1"].append(_timed_batch(batch, tmp / f"{label}-1-{r}", 1))
        times["batch2"].append(_timed_batch(batch, tmp / f"{label}-2-{r}", 2))
        times["direct"].append(_timed_direct(tmp / f"{label}-1-{r}", model, tmp / f"d{r}"))
    t1, t2, td = (min(times[k]) for k in ("batch1", "batch2", "direct"))
    runs = count
    return {
        "runs": runs,
        "t_direct_s": td,
        "t_batch1_s": t1,
        "t_batch2_s": t2,
        "thr1": runs / t1,
        "thr2": runs / t2,
        "efficiency": runs / t2 / (2 * runs / t1),
        "overhead": (t1 - td) / td,
    }


def c172p_available(tmp: Path) -> str | None:
    """``None`` if ``jsbsim:c172p`` runs, else why not."""
    scenario = nav.load_scenario(BASE).with_overrides(flight={"duration": 1.0})
    try:
        run_case(scenario, "jsbsim:c172p", tmp / "probe", log=False)
    except Exception as err:  # any failure means: skip the family
        return f"{type(err).__name__}: {err}"
    return None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=60, help="kinematic runs per family")
    parser.add_argument("--c172p-count", type=int, default=40, help="c172p runs per family")
    parser.add_argument("--repeat", type=int, default=2)
    args = parser.parse_args()
    report: dict = {}
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        report["kinematic"] = bench_family("kinematic", "kinematic", args.count, args.repeat, tmp)
        why = c172p_available(tmp)
        if why is None:
            report["c172p"] = bench_family("c172p", "jsbsim:c172p", args.c172p_count,
                                           args.repeat, tmp)  # fmt: skip
        else:
            report["c172p"] = {"skipped": why}
    for family, figures in report.items():
        if "skipped" in figures:
            print(f"{family:10s} skipped: {figures['skipped']}")
            continue
        print(
            f"{family:10s} {figures['runs']} runs: direct {figures['t_direct_s']:.2f} s, "
            f"batch 1 worker {figures['t_batch1_s']:.2f} s ({figures['thr1']:.1f} runs/s), "
            f"2 workers {figures['t_batch2_s']:.2f} s ({figures['thr2']:.1f} runs/s); "
            f"efficiency {figures['efficiency']:.2f} (target >= 0.85), "
            f"overhead {100 * figures['overhead']:.1f} % (target <= 5 %)"
        )
    print(json.dumps(report))


if __name__ == "__main__":
    main()
