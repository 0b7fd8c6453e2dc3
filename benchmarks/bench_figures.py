"""Cost of a run's figures: the garbage collections between them, and the layout pass
``savefig`` repeats.

``dnfsim run`` draws its figures after the flight and collects garbage after each one
(:func:`dnfsim.plots.data.release_memory`: a figure's renderer buffers are held by
reference cycles, and a long run's figures would pile up). A full collection walks every
object the libraries and the run keep alive (about 80 000), so the runner draws inside
:func:`dnfsim.plots.data.frozen_heap`: the objects alive before the first figure are left
out of the collections (``gc.freeze``) until the last is written. And ``tight_layout()``
leaves a placeholder layout engine on the figure, for which ``savefig`` lays the whole
figure out once more before it renders it (with nothing to place);
:func:`dnfsim.plots.common.save` removes it first (the PNGs are byte for byte the same).

The benchmark flies ``scenarios/paper.toml`` on the c172p and its kinematic twin once, then
draws the run's eight figures in rounds, interleaved (the order rotates, so a load spike or
a warm cache favours none): ``before``, the collections walking the whole heap and
``savefig``'s extra pass (the placeholder engine kept: ``common.PlaceHolderLayoutEngine``
swapped for a class no figure has, in this process only); ``frozen``, the frozen heap
alone (the extra pass kept); ``now``, both, as a run draws. Per round: the wall time of
the eight figures and the time spent in ``gc.collect``. The figures are medians over the
rounds (the best beside them); ``ratio`` is before / now (above 1: faster now),
``ratio_frozen`` before / frozen.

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
from dnfsim.plots import common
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


class _NoFigureHasIt:
    """Stands in for the placeholder layout engine's class: ``save`` then keeps it."""


def draw_once(data: FlightFigureData, out: Path, variant: str) -> tuple[float, float, int]:
    """(wall s, s in gc.collect, figures) of one drawing of the run's figures."""
    timer = CollectTimer()
    gc.collect = timer
    engine = common.PlaceHolderLayoutEngine
    if variant in ("before", "frozen"):  # savefig's extra layout pass kept
        common.PlaceHolderLayoutEngine = _NoFigureHasIt
    try:
        release_memory()  # as the runner does before it draws, in every variant
        timer.seconds = 0.0
        start = time.perf_counter()
        with contextlib.nullcontext() if variant == "before" else frozen_heap():
            written = draw_flight_figures(data, out)
        return time.perf_counter() - start, timer.seconds, len(written)
    finally:
        gc.collect = timer._collect
        common.PlaceHolderLayoutEngine = engine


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
    variants = ("before", "frozen", "now")
    times: dict[str, list[tuple[float, float]]] = {v: [] for v in variants}
    figures = 0
    with tempfile.TemporaryDirectory() as tmp:
        draw_once(data, Path(tmp), "now")  # warm: matplotlib's lazy imports, fonts
        for i in range(args.rounds):
            for name in variants[i % 3 :] + variants[: i % 3]:
                wall, in_gc, figures = draw_once(data, Path(tmp), name)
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
    result["ratio"] = float(result["before_s"]) / float(result["now_s"])
    result["ratio_frozen"] = float(result["before_s"]) / float(result["frozen_s"])
    print(
        f"  ratio before / now {result['ratio']:.3f} (before / frozen heap alone "
        f"{result['ratio_frozen']:.3f})"
    )
    print(orjson.dumps({"figures_benchmark": result}).decode())


if __name__ == "__main__":
    main()
