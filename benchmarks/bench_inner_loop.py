"""Cost of the inner loop: bare ``fdm.run()`` vs ``Aircraft.run`` with 20 Hz references.

All three fly the same model for the same simulated time from the same trimmed start:

* ``stock``: JSBSim's bundled model without the inner loop, ``fdm.run()`` in a loop;
* ``bare``: the built model (inner-loop ``<system>`` active), ``fdm.run()`` in a loop;
* ``loop``: ``Aircraft.run`` with a guidance call at 20 Hz (``state_vector()`` plus
  ``set_references(...)``), as the closed loop runs it.

The last line is one JSON object of the figures.
"""

import json
import math
import os
import sys
import time

import jsbsim

from fdm_bridge import Aircraft, GeoReference, InitialCondition, load_profile

SIM_S = 60.0
GUIDANCE_STEPS = 6
REPEATS = 3


def _timed(step, n_steps: int) -> float:
    start = time.perf_counter()
    for _ in range(n_steps):
        step()
    return time.perf_counter() - start


def _with_guidance(aircraft: Aircraft, n_steps: int) -> float:
    start = time.perf_counter()
    for k in range(n_steps // GUIDANCE_STEPS):
        n, e, d, bank, gamma, course, airspeed = aircraft.state_vector()
        aircraft.set_references(course + 0.2 * math.sin(0.01 * k), -0.001 * d, 0.0, airspeed)
        aircraft.run(GUIDANCE_STEPS)
    return time.perf_counter() - start


def _stock(name: str, n_steps: int) -> float:
    """Seconds for ``n_steps`` of the bundled model, trimmed at the profile's trim point."""
    profile = load_profile(name)
    os.environ["JSBSIM_DEBUG"] = "0"
    fdm = jsbsim.FGFDMExec(None)
    fdm.set_debug_level(0)
    fdm.load_model(profile.model)
    fdm.set_dt(1.0 / 120.0)
    fdm["ic/lat-geod-deg"], fdm["ic/long-gc-deg"] = 47.0, 8.0
    fdm["ic/h-sl-ft"] = profile.trim.altitude_m / 0.3048
    fdm["ic/vc-kts"] = profile.trim.calibrated_airspeed_kts
    fdm.run_ic()
    fdm["propulsion/set-running"] = -1
    fdm["fcs/mixture-cmd-norm"] = 1.0
    fdm["gear/gear-cmd-norm"] = fdm["gear/gear-pos-norm"] = float(profile.trim.gear_down)
    fdm["simulation/do_simple_trim"] = 1
    return _timed(fdm.run, n_steps)


def bench(name: str) -> dict:
    profile = load_profile(name)
    with Aircraft(profile) as aircraft:
        n_steps = round(SIM_S / aircraft.dt_s)
        initial = InitialCondition(ref=GeoReference(h_m=profile.trim.altitude_m))
        stock, bare, loop = math.inf, math.inf, math.inf
        for _ in range(REPEATS):
            stock = min(stock, _stock(name, n_steps))
            aircraft.start(initial)
            bare = min(bare, _timed(aircraft._fdm.run, n_steps))  # the built executive
            aircraft.start(initial)
            loop = min(loop, _with_guidance(aircraft, n_steps))
    return {
        "aircraft": name,
        "sim_s": SIM_S,
        "stock_steps_per_s": n_steps / stock,
        "bare_steps_per_s": n_steps / bare,
        "loop_steps_per_s": n_steps / loop,
        "bare_real_time_factor": SIM_S / bare,
        "loop_real_time_factor": SIM_S / loop,
        "ratio_loop_vs_bare": bare / loop,
        "ratio_loop_vs_stock": stock / loop,
    }


def main() -> None:
    results = [bench(name) for name in sys.argv[1:] or ("c172p", "f16")]
    for r in results:
        print(
            f"{r['aircraft']:>8}: stock {r['stock_steps_per_s']:7.0f} steps/s, "
            f"bare {r['bare_steps_per_s']:7.0f} steps/s ({r['bare_real_time_factor']:5.0f}x "
            f"real time), 20 Hz guidance {r['loop_steps_per_s']:7.0f} steps/s "
            f"({r['loop_real_time_factor']:5.0f}x); loop/bare {r['ratio_loop_vs_bare']:.3f}, "
            f"loop/stock {r['ratio_loop_vs_stock']:.3f}"
        )
    print(json.dumps({"inner_loop_benchmark": results}))


if __name__ == "__main__":
    main()
