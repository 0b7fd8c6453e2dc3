"""Cost of the kinematic side (issue 2): the law, the paper run, V and grad V in bulk.

Everything is measured side by side in one process, best of several repeats (the machine is
shared, so the ratios are the figures to trust):

* ``controller``: one call of ``nav.Controller(nf, scenario.control)(n)`` at states along
  the paper run (scenarios/paper.toml, 3 obstacles), versus a straightforward per-call numpy
  law written here (``nf.gradient(p[None])`` plus eq. 4a/4b on arrays). Target <= 10 us.
* ``paper run``: ``nav.simulate(scenario)`` versus a straightforward per-step numpy loop
  written here (the numpy law, RK4 on eq. 2 over the same 50 Hz zero-order hold, numpy
  clearances, the same number of steps). Target >= 4x.
* ``bulk``: V and grad V on 10^6 random points, 10 random non-overlapping obstacles in a
  world of radius 150: points per second.

The last line is one JSON object of the figures.
"""

import json
import math
import time
from pathlib import Path

import numpy as np

import nav

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "paper.toml"
CONTROLLER_TARGET_US = 10.0
RUN_SPEEDUP_TARGET = 4.0
N_STATES = 250  # states along the paper run for the per-call figures
REPEATS = 7
BULK_POINTS = 1_000_000
BULK_OBSTACLES = 10
BULK_REPEATS = 3
SEED = 20240601


def best_of(fn, repeats: int) -> float:
    """Smallest wall time (s) of ``repeats`` calls of ``fn()``."""
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


# --- the straightforward numpy reference ----------------------------------------------------


def _wrap(a):
    """Angles wrapped to [-pi, pi) with numpy."""
    return np.remainder(a + np.pi, 2.0 * np.pi) - np.pi


def numpy_law(nf: nav.DipolarNavigationFunction, params: nav.ControlParams):
    """Eq. (4a)/(4b) per call with numpy: ``f(n: (6,) array) -> [u, w1, w2, w3]`` array."""
    target = np.asarray(nf.target_ned, dtype=float)
    jid = nf.target_axis
    k_phi = np.asarray(params.k_phi, dtype=float)

    def law(n: np.ndarray) -> np.ndarray:
        p, att = n[:3], n[3:]
        grad = nf.gradient(p[None])[0]
        d = p - target
        s = 1.0 if d @ jid >= 0.0 else -1.0
        c = np.cos(att)
        sn = np.sin(att)
        j_i = np.array([c[2] * c[1], sn[2] * c[1], -sn[1]])  # body axis l_1, eq. (2)
        f1 = params.k_u * (grad @ grad) + params.k_z * (d @ d)
        u_raw = -f1 if j_i @ grad >= 0.0 else f1  # eq. (4a)
        u = u_raw if params.u_max is None else np.clip(u_raw, -params.u_max, params.u_max)
        phi_d = np.empty(3)
        phi_d[2] = np.arctan2(s * grad[1], s * grad[0])
        phi_d[1] = np.arctan2(-s * grad[2], np.hypot(grad[0], grad[1]))
        w = k_phi[1:] * _wrap(phi_d[1:] - att[1:])  # eq. (4b), omega2 and omega3
        phi_d[0] = np.arctan2(s * c[1] * w[1], s * w[0])
        if params.bank_law == "faded":  # blend the bank vector towards wings level
            fade = min(1.0, np.hypot(w[0], c[1] * w[1]) / params.bank_fade)
            phi_d[0] = np.arctan2(fade * np.sin(phi_d[0]), 1.0 - fade + fade * np.cos(phi_d[0]))
        w1 = k_phi[0] * _wrap(phi_d[0] - att[0])
        return np.array([u, w1, w[0], w[1]])

    return law


def numpy_run(scenario: nav.Scenario, n_samples: int) -> dict:
    """``n_samples`` law samples of a per-step numpy loop: RK4 on eq. (2), zero-order hold.

    Does the same per-step work as :func:`nav.simulate` (law, propagation, clearances,
    arrival test, recording), with numpy arrays; stops after ``n_samples`` samples.
    """
    nf = nav.DipolarNavigationFunction.from_scenario(scenario)
    law = numpy_law(nf, scenario.control)
    ws = scenario.workspace
    h = 1.0 / scenario.control.rate_hz
    centers = ws.centers_ned
    radii_sum = ws.vehicle_radius + ws.radii
    r_bound = ws.radius - ws.vehicle_radius
    target = np.asarray(scenario.target_ned)
    pos_tol = scenario.simulation.position_tolerance

    ang_tol = math.radians(scenario.simulation.angle_tolerance_deg)
    att_d = np.array([0.0, 0.0, scenario.target_azimuth])

    def f(n, v):  # eq. (2): [J_I(phi2, phi3) u, omega1, omega2, omega3]
        c_el = np.cos(n[4])
        return np.array(
            [
                v[0] * np.cos(n[5]) * c_el,
                v[0] * np.sin(n[5]) * c_el,
                -v[0] * np.sin(n[4]),
                v[1],
                v[2],
                v[3],
            ]
        )

    n = np.asarray(scenario.start_state, dtype=float)
    states, inputs, clear_obs, clear_bound, arrived = [], [], [], [], []
    for i in range(n_samples):
        v = law(n)
        states.append(n)
        inputs.append(v)
        clear_obs.append(np.linalg.norm(centers - n[:3], axis=1) - radii_sum)
        clear_bound.append(r_bound - np.linalg.norm(n[:3]))
        # computed like nav.simulate, but the loop stops at n_samples (the same step count)
        arrived.append(
            np.linalg.norm(n[:3] - target) <= pos_tol
            and bool(np.all(np.abs(_wrap(n[3:] - att_d)) <= ang_tol))
        )
        if i == n_samples - 1:
            break
        k1 = f(n, v)
        k2 = f(n + 0.5 * h * k1, v)
        k3 = f(n + 0.5 * h * k2, v)
        k4 = f(n + h * k3, v)
        n = n + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if not np.all(np.isfinite(n)):
            break
    return {
        "state": np.array(states),
        "inputs": np.array(inputs),
        "clearance_obstacles": np.array(clear_obs),
        "clearance_boundary": np.array(clear_bound),
        "arrived": np.array(arrived),
    }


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


def bench_controller(scenario: nav.Scenario, result: nav.KinematicResult) -> dict:
    nf = nav.DipolarNavigationFunction.from_scenario(scenario)
    idx = np.linspace(0, len(result.t) - 1, N_STATES).round().astype(int)
    states = [tuple(float(v) for v in result.state[i]) for i in idx]
    arrays = [np.array(s) for s in states]
    law = nav.Controller(nf, scenario.control)
    ref = numpy_law(nf, scenario.control)

    # The numpy law must be the same law: compare [u, w1, w2, w3] on every state.
    fast_v = np.array([law(s)[:4] for s in states])
    ref_v = np.array([ref(a) for a in arrays])
    agreement = float(np.max(np.abs(fast_v - ref_v)))

    def fast_loop():
        for s in states:
            law(s)

    def numpy_loop():
        for a in arrays:
            ref(a)

    def build():
        nav.Controller(nf, scenario.control)

    grad = nf.scalar_gradient()
    points = [s[:3] for s in states]

    def scalar_grad_loop():
        for x, y, z in points:
            grad(x, y, z)

    fast = numpy_ = scalar = math.inf
    for _ in range(REPEATS):  # interleaved, so load spikes hit both sides alike
        fast = min(fast, best_of(fast_loop, 3))
        numpy_ = min(numpy_, best_of(numpy_loop, 1))
        scalar = min(scalar, best_of(scalar_grad_loop, 3))
    construct = best_of(build, 200)
    return {
        "controller_us": fast / len(states) * 1e6,
        "numpy_controller_us": numpy_ / len(states) * 1e6,
        "controller_speedup": numpy_ / fast,
        "scalar_gradient_us": scalar / len(states) * 1e6,
        "controller_construct_us": construct * 1e6,
        "controller_states": len(states),
        "controller_numpy_max_abs_diff": agreement,
        "controller_pass": fast / len(states) * 1e6 <= CONTROLLER_TARGET_US,
    }


def bench_run(scenario: nav.Scenario) -> dict:
    result = nav.simulate(scenario)
    n_samples = len(result.t)
    states = numpy_run(scenario, n_samples)["state"]
    max_diff = float(np.max(np.abs(states[:, :3] - result.state[:, :3])))
    assert len(states) == n_samples, "the numpy loop must fly the same number of samples"
    fast = slow = math.inf
    for _ in range(REPEATS):
        fast = min(fast, best_of(lambda: nav.simulate(scenario), 1))
        slow = min(slow, best_of(lambda: numpy_run(scenario, n_samples), 1))
    return {
        "paper_status": result.status,
        "paper_t_end_s": float(result.t[-1]),
        "paper_samples": n_samples,
        "paper_run_s": fast,
        "numpy_loop_s": slow,
        "run_speedup": slow / fast,
        "paper_run_us_per_sample": fast / n_samples * 1e6,
        "numpy_loop_us_per_sample": slow / n_samples * 1e6,
        "numpy_loop_max_position_diff": max_diff,
        "run_pass": slow / fast >= RUN_SPEEDUP_TARGET,
    }


def bench_bulk() -> dict:
    rng = np.random.default_rng(SEED)
    ws = random_workspace(rng, BULK_OBSTACLES)
    nf = nav.DipolarNavigationFunction(ws, (0.0, 0.0, 0.0), 0.0, 4.0, 1e-6)
    points = random_points(rng, BULK_POINTS, ws.radius)
    value = nf.value(points)
    free = float(np.mean(value < 1.0))
    t_value = t_grad = math.inf
    for _ in range(BULK_REPEATS):
        t_value = min(t_value, best_of(lambda: nf.value(points), 1))
        t_grad = min(t_grad, best_of(lambda: nf.gradient(points), 1))
    return {
        "bulk_points": BULK_POINTS,
        "bulk_obstacles": BULK_OBSTACLES,
        "bulk_free_fraction": free,
        "value_s": t_value,
        "gradient_s": t_grad,
        "value_points_per_s": BULK_POINTS / t_value,
        "gradient_points_per_s": BULK_POINTS / t_grad,
    }


def main() -> None:
    scenario = nav.load_scenario(SCENARIO)
    result = nav.simulate(scenario)
    figures: dict = {"scenario": str(SCENARIO.name)}
    figures |= bench_controller(scenario, result)
    figures |= bench_run(scenario)
    figures |= bench_bulk()
    f = figures
    ok = {True: "PASS", False: "FAIL"}
    print(f"controller ({f['controller_states']} states along the paper run, 3 obstacles):")
    print(
        f"  nav.Controller call   {f['controller_us']:8.2f} us   "
        f"[{ok[f['controller_pass']]}: target <= {CONTROLLER_TARGET_US:g} us]"
    )
    print(f"  numpy law per call    {f['numpy_controller_us']:8.2f} us")
    print(f"  speed-up              {f['controller_speedup']:8.1f} x")
    print(f"  scalar V+grad V only  {f['scalar_gradient_us']:8.2f} us")
    print(f"  Controller() build    {f['controller_construct_us']:8.2f} us (once per run)")
    print(f"  max |numpy - fast| of [u, w1, w2, w3]: {f['controller_numpy_max_abs_diff']:.2e}")
    print(
        f"paper run ({f['paper_status']} at t = {f['paper_t_end_s']:.2f} s, "
        f"{f['paper_samples']} samples at {scenario.control.rate_hz:g} Hz):"
    )
    print(
        f"  nav.simulate          {f['paper_run_s'] * 1e3:8.1f} ms "
        f"({f['paper_run_us_per_sample']:.1f} us/sample)"
    )
    print(
        f"  numpy RK4 loop        {f['numpy_loop_s'] * 1e3:8.1f} ms "
        f"({f['numpy_loop_us_per_sample']:.1f} us/sample)"
    )
    print(
        f"  speed-up              {f['run_speedup']:8.1f} x   "
        f"[{ok[f['run_pass']]}: target >= {RUN_SPEEDUP_TARGET:g} x]"
    )
    print(
        "  max position difference along the run, RK4 vs exact propagation: "
        f"{f['numpy_loop_max_position_diff']:.2e} units"
    )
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
