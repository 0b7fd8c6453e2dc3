"""Cost of the ladder's rungs: the envelope and reduced point masses next to the JSBSim
flight, on ``scenarios/paper.toml`` with the c172p (``dnfsim run ... --ladder``'s rungs).

Each repeat flies the three rungs in turn (interleaved, so that they see the same machine
load) through the same law and guidance adapter, without a log; times are this process's
CPU time (``time.process_time``: other processes on a shared machine do not count; the
rungs are single-threaded). The reduced rung's identification is done once before timing
(a run finds it in the cache); its first cost (flying the manoeuvres on JSBSim and
fitting) is reported separately as ``identify_s``, measured in wall time with the cache
bypassed. Times are the best of the repeats; ``point_masses_vs_jsbsim`` is (envelope +
reduced) / jsbsim (target < 0.5), ``..._per_sim_s`` the same per simulated second (the
rungs end at different times). Every rung pays the law, the guidance adapter and the
collision checks at each guidance sample; the JSBSim flight adds its six JSBSim steps, the
point masses their own integration: the ratio cannot fall below twice the shared cost over
the JSBSim flight's. The last line is one JSON object of the figures.

    python benchmarks/bench_ladder.py [--repeats N]
"""

import argparse
import json
import math
import time
from pathlib import Path

import nav
from dnfsim.ladder.identify import identify
from dnfsim.models.envelope import fly_envelope
from dnfsim.models.reduced import fly_reduced
from fdm_bridge import load_profile
from fdm_bridge.flight import fly
from fdm_bridge.setup import Setup, vehicle_limits
from nav.law import make_law

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "paper.toml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    scenario = nav.load_scenario(SCENARIO)
    profile = load_profile("c172p")
    autopilot = profile.autopilot_settings.kind
    start = time.perf_counter()
    identify(profile, autopilot, use_cache=False)
    identify_s = time.perf_counter() - start
    identified, _ = identify(profile, autopilot)
    vehicle = vehicle_limits(profile, Setup.of(scenario, profile).metres_per_unit)

    def law():
        return make_law(scenario.law, scenario, vehicle)

    rungs = {
        "envelope": lambda: fly_envelope(Setup.of(scenario, profile), law()),
        "reduced": lambda: fly_reduced(
            Setup.of(scenario, profile), law(), identified.params, identified.autopilot
        ),
        "jsbsim": lambda: fly(scenario, profile, law=law()),
    }
    best = dict.fromkeys(rungs, math.inf)
    flown: dict[str, object] = {}
    for _ in range(args.repeats):
        for name, run in rungs.items():
            t0 = time.process_time()
            flown[name] = run()
            best[name] = min(best[name], time.process_time() - t0)
    for name, result in flown.items():
        print(f"{name:9s} {best[name]:7.3f} s CPU  {result.status} at t = {result.t[-1]:.1f} s")
    ratio = (best["envelope"] + best["reduced"]) / best["jsbsim"]
    per_s = {name: 1e3 * best[name] / float(r.t[-1]) for name, r in flown.items()}
    per_s_ratio = (per_s["envelope"] + per_s["reduced"]) / per_s["jsbsim"]
    print(f"envelope + reduced = {ratio:.3f} of the JSBSim flight (target < 0.5)")
    print(
        "per simulated second: "
        + ", ".join(f"{name} {ms:.2f} ms" for name, ms in per_s.items())
        + f": envelope + reduced = {per_s_ratio:.3f} of the JSBSim flight"
    )
    print(f"identification (first run, cache bypassed): {identify_s:.1f} s wall")
    figures = {f"{name}_s": round(best[name], 4) for name in rungs}
    figures |= {
        "point_masses_vs_jsbsim": round(ratio, 4),
        "point_masses_vs_jsbsim_per_sim_s": round(per_s_ratio, 4),
        "identify_s": round(identify_s, 2),
        "sim_s": {name: round(float(r.t[-1]), 2) for name, r in flown.items()},
    }
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
