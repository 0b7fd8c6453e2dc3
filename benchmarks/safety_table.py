"""The safety layer's table (docs/safety.md, "Measured"): every shipped scenario
(``scenarios/*.toml``) flown under ``[control] safety = "backup"`` by each law on each
rung of each aircraft, with each flight's status, override share, least clearance (units:
obstacles, boundary and ground at the guidance samples) and the tracking bound it measured
(:class:`nav.safe_law.SafeLaw`'s ``delta_step`` and ``delta_loiter``, A6 of the proposition).

One line per flight (tab-separated: aircraft, rung, scenario, law, status, override share,
least clearance, delta_step, delta_loiter, the filter's closed-form step bound at the
start), then one JSON object per aircraft and rung with the failures and the largest
bounds. ``--set`` applies to every scenario (the wind and the turbulence of the margins'
measurement); ``--batch FILE`` flies the first ``--count`` fields a batch file's generator
draws instead of the shipped scenarios (the ``train`` fields the margins are measured on).

    python benchmarks/safety_table.py [--aircraft c172p ...] [--rungs envelope reduced jsbsim]
        [--laws dnf-fixedwing dnf pure-pursuit] [--set KEY=VALUE ...]
        [--batch scenarios/batch/ladder-{aircraft}.toml --count 5]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

import nav
from dnfsim.batch.file import load_batch
from dnfsim.batch.generator import generate
from dnfsim.models.envelope import fly_envelope
from dnfsim.models.jsbsim import fly_jsbsim
from dnfsim.models.reduced import fly_reduced
from fdm_bridge import load_profile
from fdm_bridge.setup import Setup
from nav.safe_law import SafeLaw

ROOT = Path(__file__).resolve().parents[1]
FAILURES = ("collision", "boundary", "ground")


def fly(setup: Setup, kind: str, law_name: str) -> tuple[dict, SafeLaw]:
    """One flight of ``kind`` under the layer: its row and its law."""
    law = setup.make_law(law_name, kind)
    assert isinstance(law, SafeLaw)
    if kind == "envelope":
        flight = fly_envelope(setup, law)
    elif kind == "reduced":
        from dnfsim.ladder.identify import identify

        identified, _ = identify(setup.profile, setup.autopilot)
        flight = fly_reduced(setup, law, identified.params, identified.autopilot)
    else:
        flight = fly_jsbsim(setup, law)
    mpu = setup.metres_per_unit
    ground = (flight.h_agl_m / mpu).min()
    least = min(float(flight.clearance_obstacles.min(initial=np.inf)),
                float(flight.clearance_boundary.min()), float(ground))  # fmt: skip
    return {
        "status": flight.status,
        "override_share": law.overrides / max(law.samples, 1),
        "least_clearance": least,
        "delta_step": law.delta_step,
        "delta_loiter": law.delta_loiter,
    }, law


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--aircraft", nargs="+", default=["c172p", "J3Cub", "t6texan2", "f16"])
    ap.add_argument("--rungs", nargs="+", default=["envelope", "reduced", "jsbsim"])
    ap.add_argument("--laws", nargs="+", default=["dnf-fixedwing", "dnf", "pure-pursuit"])
    ap.add_argument("--scenarios", nargs="+", default=None, help="names (default: all)")
    ap.add_argument("--set", action="append", default=[], dest="settings")
    ap.add_argument("--batch", help="a batch file ({aircraft} is replaced by the aircraft)")
    ap.add_argument("--count", type=int, default=5)
    args = ap.parse_args()
    names = args.scenarios or sorted(p.stem for p in (ROOT / "scenarios").glob("*.toml"))
    for aircraft in args.aircraft:
        profile = load_profile(aircraft)
        if args.batch:
            spec = load_batch(args.batch.format(aircraft=aircraft))
            assert spec.generator is not None and spec.seed is not None
            fields = generate(spec.generator, spec.seed, spec.name, str(spec.path))
            scenarios = fields[: args.count]
        else:
            scenarios = [nav.load_scenario(ROOT / "scenarios" / f"{n}.toml") for n in names]
        for kind in args.rungs:
            rows = []
            for base in scenarios:
                name = base.name
                s = nav.with_settings(base, ["control.safety=backup", *args.settings])
                setup = Setup.of(s, profile)
                for law_name in args.laws:
                    row, law = fly(setup, kind, law_name)
                    rows.append(row)
                    print(aircraft, kind, name, law_name, row["status"],
                          f"{row['override_share']:.3f}", f"{row['least_clearance']:.2f}",
                          f"{row['delta_step']:.3f}", f"{row['delta_loiter']:.3f}",
                          f"{law.filter.step_bound(s.start_ned[2]):.3f}", sep="\t",
                          flush=True)  # fmt: skip
            print(json.dumps({
                "aircraft": aircraft, "rung": kind, "flights": len(rows),
                "failures": sum(r["status"] in FAILURES for r in rows),
                "override_share_median": float(np.median([r["override_share"] for r in rows])),
                "delta_step": max(r["delta_step"] for r in rows),
                "delta_loiter": max(r["delta_loiter"] for r in rows),
                "least_clearance": min(r["least_clearance"] for r in rows),
            }), flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
