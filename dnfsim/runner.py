"""One run of one model on one scenario, with its outputs: the layer the CLI and batches call."""

from __future__ import annotations

from pathlib import Path

import nav
from dnfsim.compare import compare
from dnfsim.jsonio import write_json
from fdm_bridge import FlightModelError, load_profile
from fdm_bridge.flight import fly
from fdm_bridge.flight_result import FlightResult

MODELS_HELP = '"kinematic" or "jsbsim:AIRCRAFT" (e.g. "jsbsim:c172p")'


def run_case(
    scenario: nav.Scenario,
    model: str,
    out_dir: str | Path,
    *,
    log: bool = True,
    figures: bool = False,
) -> dict:
    """Run ``model`` on ``scenario``, write ``out_dir/summary.json`` (and ``run.mcap``).

    Parameters
    ----------
    scenario : the scenario (already validated).
    model : ``"kinematic"`` or ``"jsbsim:AIRCRAFT"``.
    out_dir : created if missing.
    log : write ``run.mcap``.
    figures : draw the PNG figures too.

    Returns
    -------
    The summary dict written to ``summary.json``. For a JSBSim model it has the sections
    ``kinematic``, ``jsbsim`` and ``comparison``.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if model == "kinematic":
        result = nav.simulate(scenario)
        summary = result.summary()
        if figures:
            from dnfsim import plots

            plots.kinematic_figures(result, out)
    elif model.startswith("jsbsim:"):
        kin, flight = fly_both(scenario, model.removeprefix("jsbsim:"))
        summary = {
            "scenario": scenario.name,
            "kinematic": kin.summary(),
            "jsbsim": flight.summary(),
            "comparison": compare(kin, flight),
        }
        if figures:
            from dnfsim import plots

            plots.flight_figures(kin, flight, out)
    else:
        raise nav.InputError(f"model: unknown model {model!r} (expected {MODELS_HELP})")
    write_json(out / "summary.json", summary)
    return summary


def fly_both(scenario: nav.Scenario, aircraft: str) -> tuple[nav.KinematicResult, FlightResult]:
    """The kinematic twin and the JSBSim flight of ``aircraft`` from the same start."""
    profile = load_profile(aircraft)
    kin = nav.simulate(scenario)
    try:
        flight = fly(scenario, profile)
    except FlightModelError as err:
        raise FlightModelError(f"{scenario.source}: flying {aircraft}: {err}") from None
    return kin, flight
