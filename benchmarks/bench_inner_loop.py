"""Cost of the inner loops: bare ``fdm.run()`` vs ``Aircraft.run`` with 20 Hz references,
for each autopilot (``classic``, ``tecs``).

All fly the same model for the same simulated time from the same trimmed start:

* ``stock``: JSBSim's bundled model without the inner loop, ``fdm.run()`` in a loop;
* ``bare``: the built model (inner-loop ``<system>`` active), ``fdm.run()`` in a loop;
* ``loop``: ``Aircraft.run`` with a guidance call at 20 Hz (``state_vector()`` plus
  ``set_references(...)``), as the closed loop runs it.

Repeats interleave the autopilots, so that both see the same machine load, and times are
this process's CPU time (``time.process_time``: other processes on a shared machine do not
count; the loops are single-threaded); ``tecs_vs_classic`` is the ratio of their ``loop``
speeds (1: the same cost). The last line is one JSON object of the figures.
"""

import json
import math
import os
import sys
import time

import jsbsim

from fdm_bridge import Aircraft, GeoReference, InitialCondition, load_profile
from fdm_bridge.autopilot import AUTOPILOTS

SIM_S = 60.0
GUIDANCE_STEPS = 6
REPEATS = 5


def _timed(step, n_steps: int) -> float:
    start = time.process_time()
    for _ in range(n_steps):
        step()
    return time.process_time() - start


def _with_guidance(aircraft: Aircraft, n_steps: int) -> float:
    start = time.process_time()
    for k in range(n_steps // GUIDANCE_STEPS):
        n, e, d, bank, gamma, course, airspeed = aircraft.state_vector()
        aircraft.set_references(course + 0.2 * math.sin(0.01 * k), -0.001 * d, 0.0, airspeed)
        aircraft.run(GUIDANCE_STEPS)
    return time.process_time() - start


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


def bench(name: str) -> list[dict]:
    profile = load_profile(name)
    aircraft = {ap: Aircraft(profile, autopilot=ap) for ap in AUTOPILOTS}
    try:
        n_steps = round(SIM_S / aircraft["classic"].dt_s)
        initial = InitialCondition(ref=GeoReference(h_m=profile.trim.altitude_m))
        stock = math.inf
        bare = dict.fromkeys(AUTOPILOTS, math.inf)
        loop = dict.fromkeys(AUTOPILOTS, math.inf)
        for _ in range(REPEATS):
            stock = min(stock, _stock(name, n_steps))
            for ap, a in aircraft.items():
                a.start(initial)
                bare[ap] = min(bare[ap], _timed(a._fdm.run, n_steps))  # the built executive
                a.start(initial)
                loop[ap] = min(loop[ap], _with_guidance(a, n_steps))
    finally:
        for a in aircraft.values():
            a.close()
    return [
        {
            "aircraft": name,
            "autopilot": ap,
            "sim_s": SIM_S,
            "stock_steps_per_s": n_steps / stock,
            "bare_steps_per_s": n_steps / bare[ap],
            "loop_steps_per_s": n_steps / loop[ap],
            "bare_real_time_factor": SIM_S / bare[ap],
            "loop_real_time_factor": SIM_S / loop[ap],
            "ratio_loop_vs_bare": bare[ap] / loop[ap],
            "ratio_loop_vs_stock": stock / loop[ap],
            "tecs_vs_classic": loop["classic"] / loop["tecs"],
        }
        for ap in AUTOPILOTS
    ]


def main() -> None:
    results = [r for name in sys.argv[1:] or ("c172p", "f16") for r in bench(name)]
    for r in results:
        print(
            f"{r['aircraft']:>8} {r['autopilot']:>7}: stock {r['stock_steps_per_s']:7.0f} steps/s, "
            f"bare {r['bare_steps_per_s']:7.0f} steps/s ({r['bare_real_time_factor']:5.0f}x "
            f"real time), 20 Hz guidance {r['loop_steps_per_s']:7.0f} steps/s "
            f"({r['loop_real_time_factor']:5.0f}x); loop/bare {r['ratio_loop_vs_bare']:.3f}, "
            f"loop/stock {r['ratio_loop_vs_stock']:.3f}, tecs/classic speed "
            f"{r['tecs_vs_classic']:.3f}"
        )
    print(json.dumps({"inner_loop_benchmark": results}))


if __name__ == "__main__":
    main()
