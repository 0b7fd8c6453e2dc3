"""Cost of a run's figures, and of the garbage collections between them.

``dnfsim run`` draws its figures after the flight and collects garbage after each one
(:func:`dnfsim.plots.data.release_memory`: a figure's renderer buffers are held by
reference cycles, and a long run's figures would pile up). A full collection walks every
object the libraries and the run keep alive (about 80 000), so the runner draws inside
:func:`dnfsim.plots.data.frozen_heap`: the objects alive before the first figure are left
out of the collections (``gc.freeze``) until the last is written.

The benchmark flies ``scenarios/paper.toml`` on the c172p and its kinematic twin once, then
draws the run's eight figures in rounds, interleaved (the order alternates, so a load spike
or a warm cache favours neither): ``plain``, the collections walking the whole heap, and
``frozen``, inside ``frozen_heap()``. Per round: the wall time of the eight figures and the
time spent in ``gc.collect``. The figures are medians over the rounds (the best beside
them); ``ratio`` is plain / frozen (above 1: the frozen heap draws faster).

Run: ``python benchmarks/bench_figures.py [--rounds N]``. The last line is one JSON object
of the figures.
"""

import argparse
import contextlib
import gc
import statistics
import tempfile
import time
from pathlib import Path

import orjson

import nav
from dnfsim.models.kinematic import fly_kinematic
from dnfsim.plots.data import FlightFigureData, frozen_heap, release_memory
from dnfsim.plots.flight import draw_flight_figures
from fdm_bridge import load_profile
from fdm_bridge.flight import fly
from fdm_bridge.setup import Setup

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "paper.toml"


class CollectTimer:
    """``gc.collect`` wrapped to add up the time spent in it."""

    def __init__(self):
        self.seconds = 0.0
        self.calls = 0
        self._collect = gc.collect

    def __call__(self, *args, **kwargs):
        start = time.perf_counter()
        try:
            return self._collect(*args, **kwargs)
        finally:
            self.seconds += time.perf_counter() - start
            self.calls += 1


def draw_once(data: FlightFigureData, out: Path, frozen: bool) -> tuple[float, float, int]:
    """(wall s, s in gc.collect, figures) of one drawing of the run's figures."""
    timer = CollectTimer()
    gc.collect = timer
    try:
        release_memory()  # as the runner does before it draws, in both variants
        timer.seconds = 0.0
        start = time.perf_counter()
        with frozen_heap() if frozen else contextlib.nullcontext():
            written = draw_flight_figures(data, out)
        return time.perf_counter() - start, timer.seconds, len(written)
    finally:
        gc.collect = timer._collect


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    scenario = nav.load_scenario(SCENARIO)
    profile = load_profile("c172p")
    setup = Setup.of(scenario, profile)
    flight = fly(scenario, profile, setup=setup)
    kin = fly_kinematic(setup)
    data = FlightFigureData.of(kin, flight)
    times: dict[str, list[tuple[float, float]]] = {"plain": [], "frozen": []}
    figures = 0
    with tempfile.TemporaryDirectory() as tmp:
        draw_once(data, Path(tmp), frozen=False)  # warm: matplotlib's lazy imports, fonts
        for i in range(args.rounds):
            order = ("plain", "frozen") if i % 2 == 0 else ("frozen", "plain")
            for name in order:
                wall, in_gc, figures = draw_once(data, Path(tmp), frozen=name == "frozen")
                times[name].append((wall, in_gc))
    result: dict[str, float | int | str] = {"scenario": "paper.toml", "aircraft": "c172p",
                                            "figures": figures, "rounds": args.rounds}  # fmt: skip
    print(f"paper.toml, c172p: {figures} figures, medians of {args.rounds} interleaved rounds")
    for name, rows in times.items():
        wall = statistics.median(w for w, _ in rows)
        in_gc = statistics.median(g for _, g in rows)
        best = min(w for w, _ in rows)
        print(f"  {name:7s} {wall:6.3f} s (best {best:6.3f}), of it gc.collect {in_gc:6.3f} s")
        result |= {f"{name}_s": wall, f"{name}_best_s": best, f"{name}_gc_s": in_gc}
    ratio = float(result["plain_s"]) / float(result["frozen_s"])
    print(f"  ratio plain / frozen {ratio:.3f}")
    result["ratio"] = ratio
    print(orjson.dumps({"figures_benchmark": result}).decode())


if __name__ == "__main__":
    main()
