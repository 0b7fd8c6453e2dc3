"""Batch throughput (runs/s) with 1 and 2 workers, the batch machinery's overhead, and the
cost of starting the worker pool.

For each family (kinematic; c172p when ``jsbsim:c172p`` runs, else reported skipped):

* ``thr1``, ``thr2``: successful runs per second of :func:`dnfsim.batch.run_batch` (no
  logs, no report) with 1 and 2 local workers, end to end (generation, pool start,
  result files);
* ``efficiency = thr2 / (2 thr1)``;
* ``overhead = (t_batch_1worker - t_direct) / t_direct`` with ``t_direct`` the time of
  :func:`dnfsim.runner.run_case` called in a loop, in this process, on the same cases.

The three variants run interleaved, in alternating order from one round to the next
(1, 2, direct; direct, 2, 1; ...), and all after the pool's first start (the forkserver and
its preload of the batch module, paid once per process): neither batch pays it, both pay
the start of their own workers from the warm server (every batch makes a new pool), as a
batch run by ``dnfsim batch`` does after the server's start. That first start is measured
on its own beforehand, as the extra time of the first batch of two short runs over the
same batch run again (median of the warm rounds), and reported separately
(``pool_first_start_s``), with the warm batch of two short runs (``tiny_batch_warm_s``)
for 1 and 2 workers. The figures are medians over ``--repeat`` rounds (each round's
throughput from that round's successful runs), the best time beside them.

A run recorded as an ``error`` is not counted in a throughput, and makes the benchmark
exit with status 1 after printing its figures. Prints a table; the last line is one JSON
object.

    python benchmarks/bench_batch.py [--count 60] [--c172p-count 40] [--repeat 3]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
import tomllib
from pathlib import Path

import nav
from dnfsim.batch import run_batch
from dnfsim.batch.cases import prepare_cases
from dnfsim.batch.file import load_batch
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
TINY_REPEATS = 3
EFFICIENCY_TARGET = 0.85
OVERHEAD_TARGET = 0.05


class Failures:
    """The runs recorded as errors, per batch, for the exit status."""

    def __init__(self) -> None:
        self.batches: list[str] = []

    def check(self, what: str, summary) -> int:
        """Successful runs of a finished batch; a batch with errors is remembered."""
        if summary.ran != summary.total:
            raise RuntimeError(f"{what}: ran {summary.ran} of {summary.total} runs")
        if summary.failed:
            self.batches.append(f"{what}: {summary.failed} of {summary.total} runs failed")
        return summary.ran - summary.failed


def write_family(tmp: Path, label: str, model: str, count: int) -> Path:
    batch = tmp / f"{label}.toml"
    batch.write_text(FAMILY.format(label=label, model=model, count=count, base=BASE))
    return batch


def timed_batch(batch: Path, out: Path, workers: int, failures: Failures) -> tuple[float, int]:
    """Wall time of one batch into a fresh folder and its successful runs."""
    start = time.perf_counter()
    summary = run_batch(batch, out, workers=workers, logs=False, progress=False, report=False)
    elapsed = time.perf_counter() - start
    return elapsed, failures.check(f"{batch.stem} with {workers} worker(s) into {out}", summary)


def family_scenarios(batch: Path) -> list[nav.Scenario]:
    """The family's cases as their workers parse them (from each case's scenario text)."""
    return [
        nav.scenario_from_dict(tomllib.loads(case.text), case.id, case.text)
        for case in prepare_cases(load_batch(batch))
    ]


def timed_direct(scenarios: list[nav.Scenario], model: str, folder: Path) -> float:
    start = time.perf_counter()
    for i, scenario in enumerate(scenarios):
        run_case(scenario, model, folder / f"{i:04d}", log=False)
    return time.perf_counter() - start


def bench_pool_start(tmp: Path, failures: Failures) -> dict:
    """The first start of the worker pool, against the same small batch once warm."""
    batch = write_family(tmp, "tiny", "kinematic", 2)
    first, _ = timed_batch(batch, tmp / "tiny-first", 2, failures)
    warm: dict[int, list[float]] = {1: [], 2: []}
    for r in range(TINY_REPEATS):
        for workers in (1, 2) if r % 2 == 0 else (2, 1):
            elapsed, _ = timed_batch(batch, tmp / f"tiny-{workers}-{r}", workers, failures)
            warm[workers].append(elapsed)
    median = {w: statistics.median(v) for w, v in warm.items()}
    return {
        "pool_first_start_s": first - median[2],
        "tiny_batch_first_s": first,
        "tiny_batch_warm_s": {"1": median[1], "2": median[2]},
    }


def bench_family(
    label: str, model: str, count: int, repeat: int, tmp: Path, failures: Failures
) -> dict:
    """Throughputs, efficiency and overhead of one family (medians over ``repeat`` rounds)."""
    batch = write_family(tmp, label, model, count)
    scenarios = family_scenarios(batch)
    times: dict[str, list[float]] = {"batch1": [], "batch2": [], "direct": []}
    throughput: dict[str, list[float]] = {"batch1": [], "batch2": []}
    good = {"batch1": count, "batch2": count}

    def run(variant: str, r: int) -> None:
        if variant == "direct":
            elapsed = timed_direct(scenarios, model, tmp / f"{label}-direct-{r}")
        else:
            workers = int(variant[-1])
            elapsed, ok = timed_batch(batch, tmp / f"{label}-{workers}-{r}", workers, failures)
            good[variant] = min(good[variant], ok)
            throughput[variant].append(ok / elapsed)
        times[variant].append(elapsed)

    variants = ["batch1", "batch2", "direct"]
    for r in range(repeat):
        for variant in variants if r % 2 == 0 else variants[::-1]:
            run(variant, r)
    t1, t2, td = (statistics.median(times[v]) for v in variants)
    thr1, thr2 = (statistics.median(throughput[v]) for v in ("batch1", "batch2"))
    return {
        "runs": count,
        "rounds": repeat,
        "successful_runs": {"batch1": good["batch1"], "batch2": good["batch2"]},
        "t_direct_s": td,
        "t_batch1_s": t1,
        "t_batch2_s": t2,
        "best_s": {v: min(times[v]) for v in variants},
        "thr1": thr1,
        "thr2": thr2,
        "efficiency": thr2 / (2 * thr1) if thr1 > 0 else None,
        "efficiency_pass": thr1 > 0 and thr2 / (2 * thr1) >= EFFICIENCY_TARGET,
        "overhead": (t1 - td) / td,
        "overhead_pass": (t1 - td) / td <= OVERHEAD_TARGET,
    }


def c172p_available(tmp: Path) -> str | None:
    """``None`` if ``jsbsim:c172p`` runs, else why not."""
    scenario = nav.load_scenario(BASE).with_overrides(flight={"duration": 1.0})
    try:
        run_case(scenario, "jsbsim:c172p", tmp / "probe", log=False)
    except Exception as err:  # any failure means: skip the family
        return f"{type(err).__name__}: {err}"
    return None


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=60, help="kinematic runs per family")
    parser.add_argument("--c172p-count", type=int, default=40, help="c172p runs per family")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    failures = Failures()
    report: dict = {}
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        report["pool"] = bench_pool_start(tmp, failures)
        report["kinematic"] = bench_family("kinematic", "kinematic", args.count, args.repeat,
                                           tmp, failures)  # fmt: skip
        why = c172p_available(tmp)
        if why is None:
            report["c172p"] = bench_family("c172p", "jsbsim:c172p", args.c172p_count,
                                           args.repeat, tmp, failures)  # fmt: skip
        else:
            report["c172p"] = {"skipped": why}
    pool = report["pool"]
    print(
        f"pool first start {pool['pool_first_start_s']:.2f} s (a batch of 2 short runs: "
        f"first {pool['tiny_batch_first_s']:.2f} s, warm {pool['tiny_batch_warm_s']['1']:.2f} s "
        f"with 1 worker, {pool['tiny_batch_warm_s']['2']:.2f} s with 2); not in the figures below"
    )
    ok = {True: "PASS", False: "FAIL"}
    print(f"medians of {args.repeat} interleaved rounds")
    for family in ("kinematic", "c172p"):
        figures = report[family]
        if "skipped" in figures:
            print(f"{family:10s} skipped: {figures['skipped']}")
            continue
        print(
            f"{family:10s} {figures['runs']} runs: direct {figures['t_direct_s']:.2f} s, "
            f"batch 1 worker {figures['t_batch1_s']:.2f} s ({figures['thr1']:.1f} runs/s), "
            f"2 workers {figures['t_batch2_s']:.2f} s ({figures['thr2']:.1f} runs/s); "
            f"efficiency {figures['efficiency']:.2f} "
            f"[{ok[figures['efficiency_pass']]}: target >= {EFFICIENCY_TARGET}], "
            f"overhead {100 * figures['overhead']:.1f} % "
            f"[{ok[figures['overhead_pass']]}: target <= {100 * OVERHEAD_TARGET:g} %]"
        )
    report["failed_batches"] = failures.batches
    for line in failures.batches:
        print(f"FAILED {line}")
    print(json.dumps(report))
    return 1 if failures.batches else 0


if __name__ == "__main__":
    sys.exit(main())
