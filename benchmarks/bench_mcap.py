"""MCAP logging cost on the kinematic paper run: wall time with and without the logger (in
process, and in a forked child as ``dnfsim`` runs use it), log size per simulated minute,
and read-back speed of :func:`dnfsim.log.reader.load_channels`.

Run: ``python benchmarks/bench_mcap.py [--repeat N]``. The last line printed is one JSON
object with the figures.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import orjson

import nav
from dnfsim.log.proc import BackgroundRunLog
from dnfsim.log.reader import load_channels
from dnfsim.log.writer import RunLog

PAPER = Path(__file__).resolve().parents[1] / "scenarios" / "paper.toml"


def best_of(repeat: int, fn: Callable[[], object]) -> float:
    """Smallest wall time of ``repeat`` calls of ``fn``, s."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    scenario = nav.load_scenario(PAPER)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "run.mcap"

        def logged(writer=RunLog) -> nav.KinematicResult:
            with writer(path, scenario) as log:
                result = nav.simulate(scenario, observer=log.kinematic_observer())
                log.end("kinematic", result.status, result.detail)
                log.finish(result.summary())
            return result

        bare_s = best_of(args.repeat, lambda: nav.simulate(scenario))
        logged_s = best_of(args.repeat, logged)
        background_s = best_of(args.repeat, lambda: logged(BackgroundRunLog))
        result = logged()
        size = path.stat().st_size
        channels = load_channels(path)
        messages = sum(len(cols["t"]) for cols in channels.values())
        read_s = best_of(args.repeat, lambda: load_channels(path))
    sim_minutes = float(result.t[-1]) / 60.0
    figures = {
        "samples": int(result.t.size),
        "sim_time_s": float(result.t[-1]),
        "bare_s": bare_s,
        "logged_s": logged_s,
        "throughput_ratio_logged_to_bare": bare_s / logged_s,
        "logging_us_per_sample": (logged_s - bare_s) / result.t.size * 1e6,
        "background_s": background_s,
        "throughput_ratio_background_to_bare": bare_s / background_s,
        "log_bytes": size,
        "log_mb_per_sim_minute": size / 1e6 / sim_minutes,
        "messages": messages,
        "read_s": read_s,
        "read_messages_per_s": messages / read_s,
    }
    print(f"kinematic paper run: {figures['samples']} samples, {figures['sim_time_s']:.2f} s")
    print(f"wall time bare {bare_s * 1e3:.1f} ms, logged {logged_s * 1e3:.1f} ms "
          f"(throughput ratio {figures['throughput_ratio_logged_to_bare']:.2f}, "
          f"{figures['logging_us_per_sample']:.1f} us of logging per sample)")  # fmt: skip
    print(f"with the log written by a child process (as dnfsim runs do): "
          f"{background_s * 1e3:.1f} ms (throughput ratio "
          f"{figures['throughput_ratio_background_to_bare']:.2f})")  # fmt: skip
    print(f"log size {size / 1e6:.2f} MB = {figures['log_mb_per_sim_minute']:.2f} MB per "
          f"simulated minute")  # fmt: skip
    print(f"read-back {messages} messages in {read_s * 1e3:.1f} ms = "
          f"{figures['read_messages_per_s']:.0f} messages/s")  # fmt: skip
    print(orjson.dumps(figures).decode())


if __name__ == "__main__":
    main()
