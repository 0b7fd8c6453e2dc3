"""The per-call breakdown of one guidance sample of a JSBSim flight, for
``benchmarks/bench_closed_loop.py``: ``fdm_bridge.flight``'s calls wrapped with
``perf_counter`` accumulators (the wraps' own cost measured and taken off)."""

from __future__ import annotations

import time
from collections import defaultdict
from functools import partial

import jsbsim

import fdm_bridge.flight as flight
from fdm_bridge import Aircraft, FlightModelError
from fdm_bridge.setup import Setup

# --- the per-call breakdown ---------------------------------------------------------------

PARTS = (
    "start",
    "raw_record",
    "law",
    "translate",
    "segment_clearances",
    "set_references",
    "run",
    "to_result",
)


class Breakdown:
    """Wraps callables with perf_counter accumulators; ``overhead_s`` is one empty wrap."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = defaultdict(float)
        self.calls: dict[str, int] = defaultdict(int)
        self.overhead_s = 0.0

    def wrap(self, name: str, fn):
        seconds, calls, clock = self.seconds, self.calls, time.perf_counter

        def wrapped(*args, **kwargs):
            t0 = clock()
            out = fn(*args, **kwargs)
            seconds[name] += clock() - t0
            calls[name] += 1
            return out

        return wrapped

    def calibrate(self) -> None:
        probe = Breakdown()
        noop = probe.wrap("noop", lambda *a: None)
        n = 200_000
        for _ in range(n):
            noop(1, 2)
        self.overhead_s = probe.seconds["noop"] / n


def instrumented_fly(scenario, profile, aircraft: Aircraft) -> tuple[Breakdown, float, object]:
    """One fly() with every part of the loop timed; returns (breakdown, wall s, result)."""
    from nav.law import make_law

    bd = Breakdown()
    bd.calibrate()
    import nav.monitor as monitor

    saved = {name: getattr(flight, name) for name in ("Guidance", "_to_result")}
    saved["segment_clearances"] = monitor.segment_clearances

    def guidance(*args, **kwargs):
        adapter = saved["Guidance"](*args, **kwargs)
        adapter.translate = bd.wrap("translate", adapter.translate)  # what the flight calls
        return adapter

    flight.Guidance = guidance
    monitor.segment_clearances = bd.wrap("segment_clearances", saved["segment_clearances"])
    flight._to_result = bd.wrap("to_result", saved["_to_result"])
    for name in ("start", "raw_record", "set_references"):
        setattr(aircraft, name, bd.wrap(name, getattr(aircraft, name)))
    aircraft.run = bd.wrap("run", partial(_timed_run, aircraft, bd))
    law = make_law(scenario.law, scenario, Setup.of(scenario, profile).vehicle)
    try:
        t0 = time.perf_counter()
        result = flight.fly(scenario, profile, aircraft=aircraft, law=bd.wrap("law", law))
        wall = time.perf_counter() - t0
    finally:
        for name, fn in saved.items():
            setattr(monitor if name == "segment_clearances" else flight, name, fn)
        for name in ("start", "raw_record", "set_references", "run"):
            delattr(aircraft, name)  # back to the class methods
    return bd, wall, result


def _timed_run(aircraft: Aircraft, bd: Breakdown, n_steps: int) -> None:
    """:meth:`Aircraft.run` (the same statements) with its JSBSim steps timed apart, as
    ``jsbsim_steps``: ``run`` minus them is the Python around JSBSim's steps."""
    step, clock = aircraft._fdm.run, time.perf_counter
    try:
        t0 = clock()
        for _ in range(n_steps):
            if not step():
                raise FlightModelError(f"{aircraft.profile.source}: JSBSim run() returned False")
        bd.seconds["jsbsim_steps"] += clock() - t0
    except jsbsim.BaseError as exc:
        raise FlightModelError(f"{aircraft.profile.source}: JSBSim failed: {exc}") from None


BREAKDOWN_ROUNDS = 5
LOOP_PYTHON_TARGET_US = 20.0
BESIDE_THE_LAW = ("raw_record", "translate", "segment_clearances", "set_references")


def breakdown(scenario, profile, aircraft: Aircraft, samples: int) -> dict:
    """:data:`BREAKDOWN_ROUNDS` instrumented flights; each part's fastest round (a shared
    machine's load only adds time). ``loop_python_us``: the loop's Python per guidance
    sample beside the law: the parts of :data:`BESIDE_THE_LAW`, ``other`` (the loop body,
    the vehicle's packing and checks, the finish monitor) and the Python around JSBSim's
    steps in ``run`` (``run`` minus the steps timed inside it)."""
    rounds = []
    for _ in range(BREAKDOWN_ROUNDS):
        bd, wall, _ = instrumented_fly(scenario, profile, aircraft)
        parts = {}
        for part in PARTS:
            calls = bd.calls.get(part, 0)
            net = max(bd.seconds.get(part, 0.0) - calls * bd.overhead_s, 0.0)
            parts[part] = {"calls": calls, "s": net}
        wrap_cost = sum(bd.calls.values()) * bd.overhead_s
        other = max(wall - sum(p["s"] for p in parts.values()) - wrap_cost, 0.0)
        parts["other (loop body, checks, lists)"] = {"calls": samples, "s": other}
        steps = bd.seconds["jsbsim_steps"]
        around = max(parts["run"]["s"] - steps, 0.0)  # with the inner timer's two clock reads
        rounds.append((parts, wall, steps, around, bd.overhead_s))
    parts = {
        name: {
            "calls": p["calls"],
            "s": (s := min(r[0][name]["s"] for r in rounds)),
            "us_per_call": s / p["calls"] * 1e6 if p["calls"] else 0.0,
        }
        for name, p in rounds[0][0].items()
    }
    around = min(r[3] for r in rounds)
    beside = sum(parts[k]["s"] for k in (*BESIDE_THE_LAW, "other (loop body, checks, lists)"))
    return {
        "parts": parts,
        "wall_s": min(r[1] for r in rounds),
        "jsbsim_steps_s": min(r[2] for r in rounds),
        "python_around_run_s": around,
        "wrapper_us": min(r[4] for r in rounds) * 1e6,
        "loop_python_us": (beside + around) / samples * 1e6,
    }
