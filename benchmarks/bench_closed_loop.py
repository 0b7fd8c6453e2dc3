"""Cost of the closed loop (issue 3): ``fly()`` versus a bare ``fdm.run()`` loop.

For each aircraft, in one process and interleaved (medians over several rounds, the best
beside them, so the ratios survive a shared, noisy machine), over the same simulated time at
the same dt (1/120 s):

* ``stock``: JSBSim's bundled model (no inner loop), trimmed at the scenario's start by
  :func:`fdm_bridge.trim.trim_start` (as ``Aircraft.start`` does), ``fdm.run()`` in a
  loop;
* ``built``: the profile's built model (inner-loop ``<system>`` active), ``fdm.run()`` only;
* ``fly``: ``fdm_bridge.flight.fly(scenario, profile, aircraft=...)``, the whole closed loop
  (start: a freshly loaded model and its trim; law, translation, recording, result arrays),
  reusing one Aircraft (its build folder);
* ``fly + log``: the same streaming every guidance sample to ``run.mcap`` as ``dnfsim run``
  does (:func:`dnfsim.log.proc.open_log`), from opening the log to the finished file.

``ratio = (fly sim-s per wall-s) / (stock sim-s per wall-s)``; target >= 0.6. The CPU times
of ``fly`` and ``fly + log`` (the run's process; medians) and of the log writer
process show what the log costs where its second core is busy: the wall-time ratios assume
a free one.
``ratio_logged`` is the same for ``fly + log`` *as a single ``dnfsim run`` pays it*: the
first start of the helper process (the log writer: a fork of the run on Linux, a forkserver
elsewhere, with whatever the log's code does once per process) included. That first-start
cost is measured in :data:`FIRST_START_PROBES` fresh interpreters (``spawn``), each warming
the aircraft and then flying :data:`PROBE_SIM_S` s logged twice in a row: the first logged
flight's excess over the second, adjacent in time so that the machine's load hits both
alike (median over the probes, ``log_first_start_s``, reported on its own, with every
pair). ``ratio_logged = stock / (logged + log_first_start_s)``; ``ratio_logged_warm`` is
the steady state (``stock / logged``). Target >= 0.6 for ``ratio_logged``, and the log no
larger than 0.9 MB per simulated minute.
``ratio_real_air`` is ``fly`` in real air (:data:`REAL_AIR`: 5 m/s of wind, moderate
Dryden turbulence, position, attitude, course and airspeed noise and 0.1 s of latency)
against the stock model in the same turbulence, over the simulated time that flight lasts
(target >= 0.55). The scenario is
scenarios/paper.toml with ``flight.duration = 120`` and ``capture_radius = 0.001`` so that it
flies the whole duration; where an aircraft ends that flight within half the duration the
benchmark falls back to a level start on the target axis (and reports both). Then
instrumented ``fly()`` calls give the per-call breakdown (law / translate / raw_record / ...,
each part's fastest of :data:`BREAKDOWN_ROUNDS`; JSBSim's steps timed inside ``run``) and
the loop's Python per guidance sample beside the law (target <= 20 us).

The same rounds fly the three closed-loop figures once more with ``dnf-fixedwing``
(:data:`FIXEDWING`, made by the case's set-up for the aircraft inside the timing, as in a
run: :func:`fly_fixedwing`), on the same scenarios: ``fixedwing_ratio``,
``fixedwing_ratio_logged`` (the log writer's first start included, target >= 0.5) and
``fixedwing_ratio_real_air`` (target >= 0.55), each the law's simulated seconds per wall
second over the stock model's.

Then (unless ``--no-memory``) the peak resident memory of a long flight, as a user runs it:
``dnfsim run scenarios/paper.toml --aircraft c172p --set flight.duration=7200 --set
flight.capture_radius=0.01`` in a subprocess (figures included), the largest resident set of
that process and its children (``os.wait4``'s ``ru_maxrss``), with its wall time and log size.

Run: ``python benchmarks/bench_closed_loop.py [AIRCRAFT ...] [--no-memory | --memory-only]``
(``--memory-only``: the long flight alone). The last line is one JSON object of the figures.
"""

import argparse
import json
import multiprocessing
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import jsbsim
from closed_loop_breakdown import (
    BESIDE_THE_LAW,
    BREAKDOWN_ROUNDS,
    LOOP_PYTHON_TARGET_US,
    breakdown,
)

import fdm_bridge.flight as flight
from dnfsim.log.proc import open_log
from fdm_bridge import Aircraft, InitialCondition, load_profile
from fdm_bridge.setup import Setup
from fdm_bridge.trim import trim_start
from nav import load_scenario

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "paper.toml"
SIM_S = 120.0
DT_S = 1.0 / 120.0
REPEATS = 9
RATIO_TARGET = 0.6
LOG_MB_PER_MIN_TARGET = 0.9
REAL_AIR_TARGET = 0.55
FIRST_START_PROBES = 5
PROBE_SIM_S = 10.0
MEMORY_RUN = ["run", "scenarios/paper.toml", "--aircraft", "c172p", "--set",
              "flight.duration=7200", "--set", "flight.capture_radius=0.01"]  # fmt: skip
MEMORY_TARGET_MB = 120
FIXEDWING = "dnf-fixedwing"
FIXEDWING_LOGGED_TARGET = 0.5
FALLBACK = {"start": {"position": [-120.0, 0.0, 0.0], "attitude": [0.0, 0.0, 0.0]}}


def scenario_for(profile) -> tuple:
    """(scenario, label, paper status) of a flight that lasts (nearly) the whole SIM_S."""
    paper = load_scenario(SCENARIO).with_overrides(
        flight={"duration": SIM_S, "capture_radius": 0.001}
    )
    result = flight.fly(paper, profile)
    paper_status = f"{result.status} at t = {result.t[-1]:.2f} s ({result.detail})"
    if result.t[-1] >= 0.5 * SIM_S:
        return paper, "paper.toml", paper_status
    fallback = paper.with_overrides(**FALLBACK)
    return fallback, "paper.toml, level start at [-120, 0, 0] on the target axis", paper_status


def fly_fixedwing(scenario, profile, observer=None, aircraft=None):
    """``flight.fly`` with a fresh ``dnf-fixedwing`` (the law keeps its modes between calls),
    made as a run makes it: by the case's set-up (``Setup.make_law``), inside the timing."""
    setup = Setup.of(scenario, profile)
    law = setup.make_law(FIXEDWING)
    return flight.fly(scenario, profile, observer, aircraft, law=law, setup=setup)


REAL_AIR = {
    "environment": {
        "wind_speed_mps": 5.0,
        "wind_from_deg": 270.0,
        "turbulence": "moderate",
        "turbulence_seed": 7,
    },
    "sensors": {
        "position_sigma_m": 3.0,
        "attitude_sigma_deg": 0.5,
        "course_sigma_deg": 1.0,
        "airspeed_sigma_mps": 0.5,
        "latency_s": 0.1,
        "seed": 3,
    },
}


def stock_turbulence(fdm: jsbsim.FGFDMExec, scenario) -> None:
    """The scenario's turbulence on a stock executive, as ``Aircraft.start_turbulence``
    sets it."""
    from fdm_bridge.aircraft import FT_TO_M
    from fdm_bridge.properties import ENV
    from nav.environment import derive_seed

    env = scenario.environment
    fdm[ENV.random_seed] = env.turbulence_seed or derive_seed(scenario.seed, "turbulence")
    fdm[ENV.severity] = env.turbulence_severity
    fdm[ENV.wind_20ft_fps] = env.turbulence_wind_20ft_mps / FT_TO_M
    fdm[ENV.turb_type] = 3.0


def stock_fdm(profile, initial: InitialCondition) -> jsbsim.FGFDMExec:
    """The bundled model, trimmed as Aircraft.start trims it at ``initial``."""
    os.environ["JSBSIM_DEBUG"] = "0"
    fdm = jsbsim.FGFDMExec(jsbsim.get_default_root_dir())
    fdm.set_debug_level(0)
    fdm.load_model(profile.model)
    fdm.set_dt(DT_S)
    trim_start(fdm, profile, initial)
    return fdm


def timed_run(step, n_steps: int) -> float:
    start = time.perf_counter()
    for _ in range(n_steps):
        step()
    return time.perf_counter() - start


# --- the benchmark ------------------------------------------------------------------------


def children_cpu_s() -> float:
    """CPU time (user + system) of this process's children reaped so far, s."""
    for child in multiprocessing.active_children():  # reap the log writers that have ended
        child.join()
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


LOGGED_PARTS = ("logged", "log_open", "log_fly", "log_finish", "logged_cpu", "writer_cpu")


def timed_logged_fly(
    scenario, profile, aircraft: Aircraft, path: Path, fly=flight.fly
) -> tuple[float, ...]:
    """Wall times of fly() streaming to run.mcap exactly as ``dnfsim run`` does:
    (total, opening the log, the flight, summary and finishing the file), then the CPU
    times of the run's process and of the log writer process over the whole. ``fly``:
    ``flight.fly`` (the scenario's law) or :func:`fly_fixedwing`."""
    mpu = Setup.of(scenario, profile).metres_per_unit
    params = {"aircraft": profile.name, "metres_per_unit": mpu}
    text = Path(profile.source).read_text()
    children0, cpu0 = children_cpu_s(), time.process_time()
    t0 = time.perf_counter()
    with open_log(path, scenario, parameters=params, aircraft_profile=text) as log:
        t1 = time.perf_counter()
        flown = fly(scenario, profile, observer=log.flight_observer(mpu), aircraft=aircraft)
        t2 = time.perf_counter()
        log.end("jsbsim", flown.status, flown.detail)
        log.finish(flown.summary())
    t3 = time.perf_counter()
    cpu = time.process_time() - cpu0
    return t3 - t0, t1 - t0, t2 - t1, t3 - t2, cpu, children_cpu_s() - children0


def _first_start_probe(name: str, conn) -> None:
    """In a fresh interpreter: the aircraft warmed, then two short logged flights in a row;
    sends (first, second) wall times and the first's ``open_log`` time."""
    profile = load_profile(name)
    scenario = load_scenario(SCENARIO).with_overrides(
        flight={"duration": PROBE_SIM_S, "capture_radius": 0.001}
    )
    path = Path(tempfile.mkdtemp()) / "probe.mcap"
    with Aircraft(profile, dt_s=DT_S) as aircraft:
        flight.fly(scenario, profile, aircraft=aircraft)  # JSBSim and the loop warm
        first = timed_logged_fly(scenario, profile, aircraft, path)
        second = timed_logged_fly(scenario, profile, aircraft, path)
    conn.send((first[0], second[0], first[1]))
    conn.close()


def first_start(name: str) -> dict:
    """The log writer's first-start cost: :func:`_first_start_probe` in fresh interpreters."""
    ctx = multiprocessing.get_context("spawn")
    pairs = []
    for _ in range(FIRST_START_PROBES):
        parent, child = ctx.Pipe()
        proc = ctx.Process(target=_first_start_probe, args=(name, child))
        proc.start()
        child.close()
        pairs.append(parent.recv())
        proc.join()
        if proc.exitcode != 0:
            raise RuntimeError(f"the first-start probe failed ({proc.exitcode})")
    return {
        "aircraft": name,
        "first_start_s": statistics.median(a - b for a, b, _ in pairs),
        "pairs_s": [{"first": a, "second": b, "first_open": o} for a, b, o in pairs],
    }


def bench(name: str, first_logged: dict) -> dict:
    """The figures of one aircraft; ``first_logged``: :func:`first_start`."""
    profile = load_profile(name)
    scenario, label, paper_status = scenario_for(profile)
    initial = Setup.of(scenario, profile).initial_condition
    with Aircraft(profile, dt_s=DT_S) as aircraft:
        result = flight.fly(scenario, profile, aircraft=aircraft)
        sim_s = float(result.t[-1])
        n_steps = round(sim_s / DT_S)
        guidance_samples = len(result.t)
        log_path = Path(tempfile.mkdtemp()) / "bench.mcap"
        air = scenario.with_overrides(**REAL_AIR)
        air_initial = Setup.of(air, profile).initial_condition
        air_result = flight.fly(air, profile, aircraft=aircraft)
        air_sim_s = float(air_result.t[-1])
        air_steps = round(air_sim_s / DT_S)
        fw_sim_s = float(fly_fixedwing(scenario, profile, aircraft=aircraft).t[-1])
        fw_air_sim_s = float(fly_fixedwing(air, profile, aircraft=aircraft).t[-1])
        fw_log_path = log_path.with_name("bench-fixedwing.mcap")
        times: dict[str, list[float]] = defaultdict(list)
        for _ in range(REPEATS):  # interleaved: a load spike hits all sides alike
            fdm = stock_fdm(profile, initial)
            times["stock"].append(timed_run(fdm.run, n_steps))
            del fdm
            aircraft.start(initial)
            times["built"].append(timed_run(aircraft._fdm.run, n_steps))  # the built executive
            t0, cpu0 = time.perf_counter(), time.process_time()
            flown = flight.fly(scenario, profile, aircraft=aircraft)
            times["fly"].append(time.perf_counter() - t0)
            times["fly_cpu"].append(time.process_time() - cpu0)
            if abs(flown.t[-1] - sim_s) > 1e-6:
                raise RuntimeError(f"{name}: fly() is not deterministic ({flown.t[-1]} s)")
            logged = timed_logged_fly(scenario, profile, aircraft, log_path)
            for key, value in zip(LOGGED_PARTS, logged, strict=True):
                times[key].append(value)
            t0 = time.perf_counter()
            aircraft.start(initial)
            times["start"].append(time.perf_counter() - t0)
            fdm = stock_fdm(profile, air_initial)
            stock_turbulence(fdm, air)
            times["stock_air"].append(timed_run(fdm.run, air_steps))
            del fdm
            t0 = time.perf_counter()
            flown = flight.fly(air, profile, aircraft=aircraft)
            times["fly_air"].append(time.perf_counter() - t0)
            if flown.t[-1] != air_sim_s:
                raise RuntimeError(f"{name}: fly() in real air is not deterministic")
            for key, sc, sim in (("fly_fw", scenario, fw_sim_s), ("fly_air_fw", air, fw_air_sim_s)):
                t0 = time.perf_counter()
                flown = fly_fixedwing(sc, profile, aircraft=aircraft)
                times[key].append(time.perf_counter() - t0)
                if flown.t[-1] != sim:
                    raise RuntimeError(f"{name}: fly() with {FIXEDWING} is not deterministic")
            logged_fw = timed_logged_fly(scenario, profile, aircraft, fw_log_path, fly_fixedwing)
            times["logged_fw"].append(logged_fw[0])
        log_bytes = log_path.stat().st_size
        bd = breakdown(scenario, profile, aircraft, guidance_samples)

    med = {key: statistics.median(v) for key, v in times.items()}
    best = {key: min(v) for key, v in times.items()}
    stock, built, fly, start = med["stock"], med["built"], med["fly"], med["start"]
    log_open, log_fly, log_finish = med["log_open"], med["log_fly"], med["log_finish"]
    warm_logged = med["logged"]
    first_start_s = first_logged["first_start_s"]
    logged = warm_logged + first_start_s  # as one dnfsim run: the first start included
    stock_air, fly_air = med["stock_air"], med["fly_air"]
    loop = fly - start  # fly() without its start/trim (the bare loops are timed trimmed)
    rate = {
        k: sim_s / v
        for k, v in (("stock", stock), ("built", built), ("fly", fly), ("logged", logged))
    }
    return {
        "aircraft": name,
        "scenario": label,
        "paper_status": paper_status,
        "status": f"{result.status} ({result.detail})",
        "sim_s": sim_s,
        "dt_s": DT_S,
        "steps": n_steps,
        "guidance_samples": guidance_samples,
        "stock_s": stock,
        "built_s": built,
        "fly_s": fly,
        "start_s": start,
        "stock_steps_per_s": n_steps / stock,
        "built_steps_per_s": n_steps / built,
        "fly_steps_per_s": n_steps / fly,
        "stock_real_time_factor": rate["stock"],
        "built_real_time_factor": rate["built"],
        "fly_real_time_factor": rate["fly"],
        "ratio": rate["fly"] / rate["stock"],
        "ratio_best": best["stock"] / best["fly"],
        "rounds": REPEATS,
        "ratio_without_start": stock / loop,
        "ratio_built_vs_stock": rate["built"] / rate["stock"],
        "ratio_fly_vs_built": rate["fly"] / rate["built"],
        "ratio_pass": rate["fly"] / rate["stock"] >= RATIO_TARGET,
        "logged_s": logged,
        "log_open_s": log_open,
        "log_fly_s": log_fly,
        "log_finish_s": log_finish,
        "logged_steps_per_s": n_steps / logged,
        "logged_real_time_factor": rate["logged"],
        "log_first_start_s": first_start_s,
        "log_first_start_measured_on": first_logged["aircraft"],
        "log_first_start_pairs_s": first_logged["pairs_s"],
        "logged_warm_s": warm_logged,
        "ratio_logged": rate["logged"] / rate["stock"],
        "ratio_logged_warm": stock / warm_logged,
        "ratio_logged_pass": rate["logged"] / rate["stock"] >= RATIO_TARGET,
        "real_air_status": f"{air_result.status} ({air_result.detail})",
        "real_air_sim_s": air_sim_s,
        "stock_turbulent_s": stock_air,
        "fly_real_air_s": fly_air,
        "ratio_real_air": stock_air / fly_air,
        "ratio_real_air_pass": stock_air / fly_air >= REAL_AIR_TARGET,
        "fly_cpu_s": med["fly_cpu"],
        "logged_cpu_s": med["logged_cpu"],
        "writer_cpu_s": med["writer_cpu"],
        "log_bytes_per_sim_minute": log_bytes / sim_s * 60.0,
        "log_size_pass": log_bytes / sim_s * 60.0 <= LOG_MB_PER_MIN_TARGET * 1e6,
        "breakdown_rounds": BREAKDOWN_ROUNDS,
        "breakdown_wall_s": bd["wall_s"],
        "breakdown_wrapper_us": bd["wrapper_us"],
        "breakdown": bd["parts"],
        "jsbsim_steps_in_loop_s": bd["jsbsim_steps_s"],
        "run_python_overhead_s": bd["python_around_run_s"],
        "loop_python_us_per_sample": bd["loop_python_us"],
        "loop_python_pass": bd["loop_python_us"] <= LOOP_PYTHON_TARGET_US,
        **fixedwing_figures(
            med, rate["stock"], first_start_s, fw_sim_s, fw_air_sim_s, air_sim_s / stock_air
        ),
    }


def fixedwing_figures(med: dict, stock_rate: float, first_start_s: float, sim_s: float,
                      air_sim_s: float, stock_air_rate: float) -> dict:  # fmt: skip
    """The closed-loop figures of ``dnf-fixedwing``: its real-time factors over the stock
    model's (``stock_rate``, ``stock_air_rate``: simulated s per wall s), from the medians
    ``med`` of its rounds; ``sim_s`` and ``air_sim_s``: how long its flights last."""
    fly, logged = sim_s / med["fly_fw"], sim_s / (med["logged_fw"] + first_start_s)
    air = air_sim_s / med["fly_air_fw"]
    return {
        "fixedwing_sim_s": sim_s,
        "fixedwing_fly_s": med["fly_fw"],
        "fixedwing_logged_s": med["logged_fw"] + first_start_s,
        "fixedwing_real_air_sim_s": air_sim_s,
        "fixedwing_fly_real_air_s": med["fly_air_fw"],
        "fixedwing_ratio": fly / stock_rate,
        "fixedwing_ratio_logged": logged / stock_rate,
        "fixedwing_ratio_logged_pass": logged / stock_rate >= FIXEDWING_LOGGED_TARGET,
        "fixedwing_ratio_real_air": air / stock_air_rate,
        "fixedwing_ratio_real_air_pass": air / stock_air_rate >= REAL_AIR_TARGET,
    }


def report(r: dict) -> None:
    ok = "PASS" if r["ratio_pass"] else "FAIL"
    print(f"{r['aircraft']}: {r['scenario']} (medians of {r['rounds']} interleaved rounds)")
    print(f"  paper.toml (120 s, capture 0.001) on this aircraft: {r['paper_status']}")
    print(
        f"  flown: {r['status']}, {r['sim_s']:.2f} sim-s = {r['steps']} steps at "
        f"dt = 1/{1 / r['dt_s']:.0f} s, {r['guidance_samples']} guidance samples"
    )
    for key, what in (
        ("stock", "bare fdm.run(), stock model"),
        ("built", "bare fdm.run(), built model (inner-loop XML)"),
        ("fly", "fly() closed loop"),
        ("logged", "fly() + run.mcap, as one dnfsim run"),
    ):
        print(
            f"  {what:<46} {r[key + '_s'] * 1e3:8.1f} ms  {r[key + '_steps_per_s']:8.0f} steps/s"
            f"  {r[key + '_real_time_factor']:6.0f}x real time"
        )
    print(
        f"  ratio fly/stock {r['ratio']:.3f} (best {r['ratio_best']:.3f}) "
        f"[{ok}: target >= {RATIO_TARGET}]  "
        f"(without fly's start/trim {r['start_s'] * 1e3:.1f} ms: {r['ratio_without_start']:.3f}); "
        f"built/stock {r['ratio_built_vs_stock']:.3f}, fly/built {r['ratio_fly_vs_built']:.3f}"
    )
    ok_logged = "PASS" if r["ratio_logged_pass"] else "FAIL"
    pairs = r["log_first_start_pairs_s"]
    ok_size = "PASS" if r["log_size_pass"] else "FAIL"
    print(
        f"  ratio (fly + log)/stock {r['ratio_logged']:.3f} [{ok_logged}: target >= "
        f"{RATIO_TARGET}] (the log writer's first start included; steady state "
        f"{r['ratio_logged_warm']:.3f}); log size {r['log_bytes_per_sim_minute'] / 1e6:.2f} MB "
        f"per simulated minute [{ok_size}: target <= {LOG_MB_PER_MIN_TARGET}]"
    )
    print(
        f"    first-start cost {r['log_first_start_s'] * 1e3:.1f} ms (median of "
        f"{len(pairs)} fresh processes on {r['log_first_start_measured_on']}, first minus "
        f"second {PROBE_SIM_S:g} s logged flight: "
        + ", ".join(f"{(p['first'] - p['second']) * 1e3:.0f}" for p in pairs)
        + f" ms); steady state {r['logged_warm_s'] * 1e3:.1f} ms: opening the log "
        f"{r['log_open_s'] * 1e3:.1f} ms, the flight streaming to it "
        f"{r['log_fly_s'] * 1e3:.1f} ms (plain fly() {r['fly_s'] * 1e3:.1f} ms), summary and "
        f"finishing the file {r['log_finish_s'] * 1e3:.1f} ms"
    )
    print(
        f"    CPU: the run's process {r['logged_cpu_s'] * 1e3:.1f} ms (plain fly() "
        f"{r['fly_cpu_s'] * 1e3:.1f} ms), the log writer process {r['writer_cpu_s'] * 1e3:.1f} ms "
        "(on the other core when it is free)"
    )
    ok_air = "PASS" if r["ratio_real_air_pass"] else "FAIL"
    print(
        f"  real air (wind, moderate turbulence, sensor noise and latency): "
        f"{r['real_air_status']}, {r['real_air_sim_s']:.2f} sim-s; fly() "
        f"{r['fly_real_air_s'] * 1e3:.1f} ms vs the stock model in the same turbulence "
        f"{r['stock_turbulent_s'] * 1e3:.1f} ms: ratio {r['ratio_real_air']:.3f} [{ok_air}: "
        f"target >= {REAL_AIR_TARGET}]"
    )
    print(
        f"  breakdown: each part's fastest of {r['breakdown_rounds']} instrumented fly() "
        f"({r['breakdown_wall_s'] * 1e3:.1f} ms wall, {r['breakdown_wrapper_us']:.2f} us timer "
        "cost per call removed):"
    )
    total = sum(p["s"] for p in r["breakdown"].values())
    for part, p in r["breakdown"].items():
        print(
            f"    {part:<34} {p['calls']:6d} calls {p['us_per_call']:9.2f} us/call "
            f"{p['s'] * 1e3:8.2f} ms {p['s'] / total:6.1%}"
        )
    steps_ms, python_ms = r["jsbsim_steps_in_loop_s"] * 1e3, r["run_python_overhead_s"] * 1e3
    print(
        f"    (of run: JSBSim's steps {steps_ms:.1f} ms, timed inside it (bare, the built model "
        f"steps in {r['built_s'] * 1e3:.1f} ms), the Python around them {python_ms:.1f} ms)"
    )
    ok_py = "PASS" if r["loop_python_pass"] else "FAIL"
    print(
        f"  the loop's Python beside the law: {r['loop_python_us_per_sample']:.1f} us per guidance "
        f"sample [{ok_py}: target <= {LOOP_PYTHON_TARGET_US:g}] ({' + '.join(BESIDE_THE_LAW)} "
        "+ other + the Python around JSBSim's steps)"
    )
    ok_fw = "PASS" if r["fixedwing_ratio_logged_pass"] else "FAIL"
    ok_fw_air = "PASS" if r["fixedwing_ratio_real_air_pass"] else "FAIL"
    print(
        f"  {FIXEDWING} (same rounds, {r['fixedwing_sim_s']:.2f} sim-s; in real air "
        f"{r['fixedwing_real_air_sim_s']:.2f}): fly()/stock {r['fixedwing_ratio']:.3f}, "
        f"(fly + log)/stock {r['fixedwing_ratio_logged']:.3f} [{ok_fw}: target >= "
        f"{FIXEDWING_LOGGED_TARGET}], real air {r['fixedwing_ratio_real_air']:.3f} "
        f"[{ok_fw_air}: target >= {REAL_AIR_TARGET}]"
    )


def peak_memory() -> dict:
    """Peak resident memory of ``dnfsim MEMORY_RUN`` (the process and its children)."""
    root = Path(__file__).resolve().parent.parent
    with tempfile.TemporaryDirectory() as out:
        cmd = [sys.executable, "-m", "dnfsim.cli", *MEMORY_RUN, "--out", out]
        t0 = time.perf_counter()
        proc = subprocess.Popen(cmd, cwd=root, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
        code = os.waitstatus_to_exitcode(status)
        if code != 0:
            raise SystemExit(f"{' '.join(cmd)} failed ({code}): {proc.stderr.read().decode()}")
        log_bytes = (Path(out) / "run.mcap").stat().st_size
    return {
        "command": "dnfsim " + " ".join(MEMORY_RUN),
        "peak_rss_mb": usage.ru_maxrss / 1024,  # kB on Linux
        "wall_s": wall,
        "log_mb": log_bytes / 1e6,
    }


def report_memory(memory: dict) -> None:
    ok_mem = "PASS" if memory["peak_rss_mb"] <= MEMORY_TARGET_MB else "FAIL"
    print(f"{memory['command']}: peak resident memory {memory['peak_rss_mb']:.1f} MB "
          f"[{ok_mem}: target <= {MEMORY_TARGET_MB}], {memory['wall_s']:.1f} s, log "
          f"{memory['log_mb']:.0f} MB")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("aircraft", nargs="*", default=["c172p", "f16"])
    parser.add_argument("--no-memory", action="store_true", help="skip the long flight")
    parser.add_argument("--memory-only", action="store_true", help="only the long flight")
    args = parser.parse_args()
    if args.memory_only:
        memory = peak_memory()
        report_memory(memory)
        print(json.dumps({"long_flight_memory": memory}))
        return
    first_logged = first_start(args.aircraft[0])  # a per-process cost: one aircraft's
    results = [bench(name, first_logged) for name in args.aircraft]
    for r in results:
        report(r)
    memory = None if args.no_memory else peak_memory()
    if memory is not None:
        report_memory(memory)
    print(
        json.dumps(
            {
                "closed_loop_benchmark": results,
                "long_flight_memory": memory,
                "all_pass": all(
                    r["ratio_pass"] and r["ratio_logged_pass"] and r["log_size_pass"]
                    for r in results
                ),
            }
        )
    )


if __name__ == "__main__":
    main()
