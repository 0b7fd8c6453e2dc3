"""Cost of the kinematic side: the law, the paper run, V and grad V in bulk.

Everything is measured side by side in one process, the variants interleaved in rounds
(every round runs each variant once, so a load spike on the shared machine hits all alike);
the figures are the median over the rounds, the best beside it, and the ratios are the
figures to trust:

* ``controller``: one call of ``nav.Controller(nf, scenario.control)(n)`` at states along
  the paper run (scenarios/paper.toml, 3 obstacles), against two straightforward laws
  written here from the formulas of eq. (3) and (4a)/(4b): on plain floats (the strongest
  straightforward implementation) and with numpy arrays (per call, numpy over the
  obstacles). All three must give the same command (every field of :class:`nav.Command`).
  Target <= 10 us.
* ``dnf-fixedwing``: one call of the law ``dnf-fixedwing`` (:mod:`nav.fixedwing`, the
  kinematic vehicle's defaults) at states along its own kinematic run of the same scenario
  (3 obstacles), interleaved with ``nav.Controller`` at the same states (the paper's law,
  beside it), timed in windows of 25 calls (:func:`windowed`), the CPU time beside the wall
  time. Its per-call path is plain floats (the scalar V, grad V and Hessian of
  :meth:`nav.DipolarNavigationFunction.scalar_hessian`; tests/nav/test_fixedwing_scalar.py
  checks it against the law on the vectorised numpy path). Target <= 30 us.
* ``paper run``: ``nav.simulate(scenario)`` against straightforward loops written here doing
  the same per-step work as nav/simulate.py: the law, the exact zero-order-hold propagation
  of eq. (2) (the same integrator, the same step ``1 / rate_hz``), the clearance of every
  obstacle along the step's chord and of the boundary at its end, the collision exit (the
  law once more at the colliding state), the capture-sphere test with the finish line's
  alignment, the six-state convergence stop, the recording, and the same
  :class:`nav.KinematicResult` at the end (its detail sentence included):

  - ``float loop``: plain floats throughout: the plain-float law above and the closed-form
    propagation written out here (the strongest straightforward implementation);
  - ``numpy loop``: the numpy law above, the same closed form and the chord clearances on
    numpy arrays (the vectorised style, beside it).

  Both must give nav.simulate's result (status, detail, samples, every array within
  :data:`AGREEMENT_UNITS`) on the paper run and on every check case (:data:`CHECK_CASES`:
  each scenario file, a boundary collision, a timeout), else the benchmark stops with an
  error. ``run_vs_float_loop`` is the honest speed-up of nav.simulate's code; expect about
  1: both do the same float work.
* ``bulk``: V and grad V on 10^6 random points, 10 random non-overlapping obstacles in a
  world of radius 150: points per second.

The last line is one JSON object of the figures.
"""

import json
import statistics
import time
from pathlib import Path

import numpy as np
from nav_references import float_law, float_run, numpy_law, numpy_run

import nav
from nav.law import make_law

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "scenarios" / "paper.toml"
CONTROLLER_TARGET_US = 10.0
FIXEDWING_TARGET_US = 30.0
FIXEDWING_WINDOW = 25  # calls per timed window of the dnf-fixedwing figure (see windowed)
N_STATES = 250  # states along the paper run for the per-call figures
REPEATS = 9
BULK_POINTS = 1_000_000
BULK_OBSTACLES = 10
BULK_REPEATS = 3
SEED = 20240601
# the references must fly the same run: same status, detail and samples, arrays within this
AGREEMENT_UNITS = 1e-6
# the runs besides the paper run that the references must reproduce (name, file, overrides)
CHECK_CASES = (
    *((f"{path.stem}.toml", path, {}) for path in sorted((ROOT / "scenarios").glob("*.toml"))),
    ("paper.toml at 1 Hz, u_max 60 (boundary collision)", SCENARIO,
     {"control": {"rate_hz": 1.0, "u_max": 60.0}}),
    ("paper.toml for 20 s (timeout)", SCENARIO, {"simulation": {"duration": 20.0}}),
)  # fmt: skip


def timed(fn, inner: int = 1) -> float:
    """Wall time (s) of ``inner`` calls of ``fn()``."""
    start = time.perf_counter()
    for _ in range(inner):
        fn()
    return time.perf_counter() - start


def interleaved(fns: dict, rounds: int, inner: int = 1) -> tuple[dict, dict]:
    """(median, best) time of ``inner`` calls of each function over ``rounds`` rounds, every
    round running each in turn, in an order rotated from round to round, so that load
    spikes hit all alike."""
    times: dict[str, list[float]] = {name: [] for name in fns}
    names = list(fns)
    for r in range(rounds):
        for name in names[r % len(names) :] + names[: r % len(names)]:
            times[name].append(timed(fns[name], inner))
    return (
        {name: statistics.median(v) for name, v in times.items()},
        {name: min(v) for name, v in times.items()},
    )


# --- the bulk workspace -------------------------------------------------------------------


def random_workspace(rng: np.random.Generator, m: int, radius: float = 150.0) -> nav.Workspace:
    """``m`` non-overlapping obstacles of radius 5-20 inside the world, clear of the origin."""
    vehicle = 2.0
    obstacles: list[nav.Obstacle] = []
    while len(obstacles) < m:
        r = float(rng.uniform(5.0, 20.0))
        c = rng.uniform(-radius, radius, 3)
        if np.linalg.norm(c) + r + vehicle >= 0.9 * radius or np.linalg.norm(c) <= r + 10.0:
            continue
        if all(np.linalg.norm(c - o.center_ned) > r + o.radius + 2.0 * vehicle for o in obstacles):
            obstacles.append(nav.Obstacle(tuple(float(x) for x in c), r))
    ws = nav.Workspace(radius=radius, vehicle_radius=vehicle, obstacles=tuple(obstacles))
    ws.validate("bench_nav")
    return ws


def random_points(rng: np.random.Generator, n: int, radius: float) -> np.ndarray:
    """``n`` points uniform in the ball of ``radius``."""
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    return d * (radius * rng.uniform(size=n) ** (1.0 / 3.0))[:, None]


# --- the benchmarks -----------------------------------------------------------------------


def loop(fn, inputs):
    """A function that calls ``fn`` on each of ``inputs``."""

    def run():
        for s in inputs:
            fn(s)

    return run


def bench_controller(scenario: nav.Scenario, result: nav.KinematicResult) -> dict:
    nf = nav.DipolarNavigationFunction.from_scenario(scenario)
    idx = np.linspace(0, len(result.t) - 1, N_STATES).round().astype(int)
    states = [tuple(float(v) for v in result.state[i]) for i in idx]
    arrays = [np.array(s) for s in states]
    law = nav.Controller(nf, scenario.control)
    plain = float_law(nf, scenario.control)
    ref = numpy_law(nf, scenario.control)

    # the references must be the same law: the whole command on every state
    fast_v = np.array([law(s) for s in states])
    float_diff = float(np.max(np.abs(fast_v - np.array([plain(s) for s in states]))))
    numpy_diff = float(np.max(np.abs(fast_v - np.array([ref(a) for a in arrays]))))
    for name, diff in (("float", float_diff), ("numpy", numpy_diff)):
        if diff > 1e-9:
            raise RuntimeError(f"the {name} law differs from nav.Controller by {diff}")

    grad = nf.scalar_gradient()
    points = [s[:3] for s in states]

    def scalar_grad_loop():
        for x, y, z in points:
            grad(x, y, z)

    median, best = interleaved(
        {"fast": loop(law, states), "float": loop(plain, states), "numpy": loop(ref, arrays),
         "scalar": scalar_grad_loop},
        REPEATS, inner=3,
    )  # fmt: skip
    construct = timed(lambda: nav.Controller(nf, scenario.control), 200) / 200
    per_call = {k: v / (3 * len(states)) * 1e6 for k, v in median.items()}
    best_call = {k: v / (3 * len(states)) * 1e6 for k, v in best.items()}
    return {
        "controller_us": per_call["fast"],
        "controller_best_us": best_call["fast"],
        "float_controller_us": per_call["float"],
        "numpy_controller_us": per_call["numpy"],
        "controller_vs_float": per_call["float"] / per_call["fast"],
        "controller_vs_numpy": per_call["numpy"] / per_call["fast"],
        "scalar_gradient_us": per_call["scalar"],
        "controller_construct_us": construct * 1e6,
        "controller_states": len(states),
        "controller_float_max_abs_diff": float_diff,
        "controller_numpy_max_abs_diff": numpy_diff,
        "controller_pass": per_call["fast"] <= CONTROLLER_TARGET_US,
    }


def windowed(laws: dict, states: list, rounds: int, window: int) -> dict:
    """Per-call wall time (median and best) and CPU time (median) of each law, timed in
    windows of ``window`` consecutive calls, every window running each law in turn in an
    order rotated from window to window, over ``rounds`` passes over ``states``.

    A window (about 0.6 ms for dnf-fixedwing) is shorter than a scheduler time slice: on
    the shared machine a 250-call pass (6 ms) is preempted nearly every time, and its wall
    time then measures the other jobs (the CPU time beside it shows it)."""
    wall: dict[str, list[float]] = {name: [] for name in laws}
    cpu: dict[str, list[float]] = {name: [] for name in laws}
    names = list(laws)
    chunks = [states[i : i + window] for i in range(0, len(states), window)]
    for r in range(rounds):
        for c, chunk in enumerate(chunks):
            k = (r + c) % len(names)
            for name in names[k:] + names[:k]:
                law = laws[name]
                start, start_cpu = time.perf_counter(), time.process_time()
                for n in chunk:
                    law(n)
                wall[name].append((time.perf_counter() - start) / len(chunk) * 1e6)
                cpu[name].append((time.process_time() - start_cpu) / len(chunk) * 1e6)
    return {
        name: (statistics.median(wall[name]), min(wall[name]), statistics.median(cpu[name]))
        for name in laws
    }


def bench_fixedwing(scenario: nav.Scenario) -> dict:
    law = make_law("dnf-fixedwing", scenario)
    run = nav.simulate(scenario, law=law)
    idx = np.linspace(0, len(run.t) - 1, N_STATES).round().astype(int)
    states = [tuple(float(v) for v in run.state[i]) for i in idx]
    paper = nav.Controller(nav.DipolarNavigationFunction.from_scenario(scenario), scenario.control)
    figures = windowed({"fixedwing": law, "paper": paper}, states, REPEATS, FIXEDWING_WINDOW)
    (fw, fw_best, fw_cpu), (pl, _, pl_cpu) = figures["fixedwing"], figures["paper"]
    construct = timed(lambda: make_law("dnf-fixedwing", scenario), 50) / 50
    return {
        "fixedwing_us": fw,
        "fixedwing_best_us": fw_best,
        "fixedwing_cpu_us": fw_cpu,
        "fixedwing_paper_law_us": pl,
        "fixedwing_paper_law_cpu_us": pl_cpu,
        "fixedwing_vs_paper_law": fw / pl,
        "fixedwing_construct_us": construct * 1e6,
        "fixedwing_states": len(states),
        "fixedwing_window_calls": FIXEDWING_WINDOW,
        "fixedwing_run_status": run.status,
        "fixedwing_pass": fw <= FIXEDWING_TARGET_US,
    }


def agreement(result: nav.KinematicResult, ref: nav.KinematicResult, name: str) -> float:
    """Largest state difference of a reference run from ``result``; raises unless the two end
    alike (status, detail, samples) with every array within :data:`AGREEMENT_UNITS`."""
    if (ref.status, ref.detail, len(ref.t)) != (result.status, result.detail, len(result.t)):
        raise RuntimeError(
            f"{name} ends {ref.status} ({ref.detail}) after {len(ref.t)} samples, "
            f"nav.simulate {result.status} ({result.detail}) after {len(result.t)}"
        )
    for key in ("t", "state", "inputs", "phi_d", "v", "grad_v", "u_raw",
                "clearance_obstacles", "clearance_boundary"):  # fmt: skip
        worst = float(np.max(np.abs(getattr(ref, key) - getattr(result, key)), initial=0.0))
        if not worst <= AGREEMENT_UNITS:
            raise RuntimeError(f"{name}: {key} differs from nav.simulate by {worst}")
    return float(np.max(np.abs(ref.state - result.state)))


def check_cases() -> dict:
    """Both references against nav.simulate on every :data:`CHECK_CASES` run."""
    out = {}
    for label, path, overrides in CHECK_CASES:
        scenario = nav.load_scenario(path)
        if overrides:
            scenario = scenario.with_overrides(**overrides)
        result = nav.simulate(scenario)
        out[label] = {
            "status": result.status,
            "detail": result.detail,
            "samples": len(result.t),
            "float_max_state_diff": agreement(result, float_run(scenario), f"float loop, {label}"),
            "numpy_max_state_diff": agreement(result, numpy_run(scenario), f"numpy loop, {label}"),
        }
    return out


def bench_run(scenario: nav.Scenario) -> dict:
    result = nav.simulate(scenario)
    float_diff = agreement(result, float_run(scenario), "float loop, paper run")
    numpy_diff = agreement(result, numpy_run(scenario), "numpy loop, paper run")
    median, best = interleaved(
        {"fast": lambda: nav.simulate(scenario), "float": lambda: float_run(scenario),
         "numpy": lambda: numpy_run(scenario)},
        REPEATS,
    )  # fmt: skip
    n = len(result.t)
    return {
        "paper_status": result.status,
        "paper_t_end_s": float(result.t[-1]),
        "paper_samples": n,
        "paper_run_s": median["fast"],
        "float_loop_s": median["float"],
        "numpy_loop_s": median["numpy"],
        "paper_run_best_s": best["fast"],
        "float_loop_best_s": best["float"],
        "numpy_loop_best_s": best["numpy"],
        "run_vs_float_loop": median["float"] / median["fast"],
        "run_vs_numpy_loop": median["numpy"] / median["fast"],
        "run_vs_float_loop_best": best["float"] / best["fast"],
        "run_vs_numpy_loop_best": best["numpy"] / best["fast"],
        "paper_run_us_per_sample": median["fast"] / n * 1e6,
        "float_loop_us_per_sample": median["float"] / n * 1e6,
        "numpy_loop_us_per_sample": median["numpy"] / n * 1e6,
        "float_loop_max_state_diff": float_diff,
        "numpy_loop_max_state_diff": numpy_diff,
    }


def bench_bulk() -> dict:
    rng = np.random.default_rng(SEED)
    ws = random_workspace(rng, BULK_OBSTACLES)
    nf = nav.DipolarNavigationFunction(ws, (0.0, 0.0, 0.0), 0.0, 4.0, 1e-6)
    points = random_points(rng, BULK_POINTS, ws.radius)
    free = float(np.mean(nf.value(points) < 1.0))
    median, _ = interleaved(
        {"value": lambda: nf.value(points), "gradient": lambda: nf.gradient(points)},
        BULK_REPEATS,
    )
    return {
        "bulk_points": BULK_POINTS,
        "bulk_obstacles": BULK_OBSTACLES,
        "bulk_free_fraction": free,
        "value_s": median["value"],
        "gradient_s": median["gradient"],
        "value_points_per_s": BULK_POINTS / median["value"],
        "gradient_points_per_s": BULK_POINTS / median["gradient"],
    }


def main() -> None:
    scenario = nav.load_scenario(SCENARIO)
    result = nav.simulate(scenario)
    figures: dict = {"scenario": str(SCENARIO.name), "rounds": REPEATS}
    figures |= bench_controller(scenario, result)
    figures |= bench_fixedwing(scenario)
    figures["checks"] = check_cases()
    figures |= bench_run(scenario)
    figures |= bench_bulk()
    f = figures
    ok = {True: "PASS", False: "FAIL"}
    print(f"medians of {REPEATS} interleaved rounds (best in brackets)")
    print(f"controller ({f['controller_states']} states along the paper run, 3 obstacles):")
    print(
        f"  nav.Controller call   {f['controller_us']:8.2f} us ({f['controller_best_us']:.2f})  "
        f"[{ok[f['controller_pass']]}: target <= {CONTROLLER_TARGET_US:g} us]"
    )
    print(
        f"  plain-float law       {f['float_controller_us']:8.2f} us   "
        f"({f['controller_vs_float']:.2f} x nav.Controller)"
    )
    print(
        f"  numpy law             {f['numpy_controller_us']:8.2f} us   "
        f"({f['controller_vs_numpy']:.1f} x nav.Controller)"
    )
    print(f"  scalar V+grad V only  {f['scalar_gradient_us']:8.2f} us")
    print(f"  Controller() build    {f['controller_construct_us']:8.2f} us (once per run)")
    print(
        "  max |reference - nav.Controller| of the command: "
        f"float {f['controller_float_max_abs_diff']:.1e}, "
        f"numpy {f['controller_numpy_max_abs_diff']:.1e}"
    )
    print(
        f"dnf-fixedwing ({f['fixedwing_states']} states along its kinematic run, "
        f"{f['fixedwing_run_status']}, 3 obstacles; windows of {f['fixedwing_window_calls']} "
        "calls):"
    )
    print(
        f"  law call              {f['fixedwing_us']:8.2f} us ({f['fixedwing_best_us']:.2f})  "
        f"[{ok[f['fixedwing_pass']]}: target <= {FIXEDWING_TARGET_US:g} us], CPU "
        f"{f['fixedwing_cpu_us']:.2f} us"
    )
    print(
        f"  nav.Controller there  {f['fixedwing_paper_law_us']:8.2f} us          CPU "
        f"{f['fixedwing_paper_law_cpu_us']:.2f} us "
        f"(dnf-fixedwing = {f['fixedwing_vs_paper_law']:.1f} x the paper's law)"
    )
    print(f"  make_law() build      {f['fixedwing_construct_us']:8.2f} us (once per run)")
    print("the references reproduce nav.simulate (status, detail, samples, arrays) on:")
    for label, c in f["checks"].items():
        print(
            f"  {label:<52} {c['status']:<9} {c['samples']:6d} samples, states within "
            f"{c['float_max_state_diff']:.1e} (float), {c['numpy_max_state_diff']:.1e} (numpy)"
        )
    print(
        f"paper run ({f['paper_status']}, {f['paper_samples']} samples to t = "
        f"{f['paper_t_end_s']:.2f} s at {scenario.control.rate_hz:g} Hz; the loops end alike):"
    )
    for key, what in (("paper_run", "nav.simulate"), ("float_loop", "plain-float loop"),
                      ("numpy_loop", "numpy loop")):  # fmt: skip
        line = (
            f"  {what:<21} {f[key + '_s'] * 1e3:8.1f} ms ({f[key + '_best_s'] * 1e3:.1f}) "
            f"{f[key + '_us_per_sample']:.1f} us/sample"
        )
        if key != "paper_run":
            vs = "run_vs_" + key
            line += f": speed-up of nav.simulate {f[vs]:.2f} ({f[vs + '_best']:.2f})"
        print(line)
    print(
        f"bulk ({f['bulk_points']:,} points, {f['bulk_obstacles']} obstacles, "
        f"{f['bulk_free_fraction']:.1%} in free space):"
    )
    print(
        f"  V                     {f['value_points_per_s'] / 1e6:8.2f} M points/s "
        f"({f['value_s'] * 1e3:.0f} ms)"
    )
    print(
        f"  grad V                {f['gradient_points_per_s'] / 1e6:8.2f} M points/s "
        f"({f['gradient_s'] * 1e3:.0f} ms)"
    )
    print(json.dumps({"nav_benchmark": figures}))


if __name__ == "__main__":
    main()
