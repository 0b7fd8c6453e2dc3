"""One run of one model on one scenario, with its outputs: the layer the CLI and batches call."""

from __future__ import annotations

from pathlib import Path

import nav
from dnfsim.compare import compare
from dnfsim.jsonio import write_json
from dnfsim.logwriter import RunLog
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
    log : write ``run.mcap`` (for a JSBSim model: the kinematic twin's channels and the
        whole summary; the flight's own channels are not logged yet).
    figures : draw the PNG figures too.

    Returns
    -------
    The summary dict written to ``summary.json``. For a JSBSim model it has the sections
    ``kinematic``, ``jsbsim`` and ``comparison``.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if not (model == "kinematic" or model.startswith("jsbsim:")):
        raise nav.InputError(f"model: unknown model {model!r} (expected {MODELS_HELP})")
    if log:
        with RunLog(out / "run.mcap", scenario, parameters={"model": model}) as run_log:
            summary = _run(scenario, model, out, figures, run_log)
            run_log.finish(summary)
    else:
        summary = _run(scenario, model, out, figures, None)
    write_json(out / "summary.json", summary)
    return summary


def _run(scenario: nav.Scenario, model: str, out: Path, figures: bool, run_log) -> dict:
    observer = None if run_log is None else run_log.kinematic_observer()
    if model == "kinematic":
        result = nav.simulate(scenario, observer=observer)
        if run_log is not None:
            run_log.end("kinematic", result.status, result.detail)
        summary = result.summary()
        if figures:
            from dnfsim import plots

            plots.kinematic_figures(result, out)
    else:
        kin, flight = fly_both(scenario, model.removeprefix("jsbsim:"), observer)
        if run_log is not None:
            run_log.end("kinematic", kin.status, kin.detail)
        summary = {
            "scenario": scenario.name,
            "kinematic": kin.summary(),
            "jsbsim": flight.summary(),
            "comparison": compare(kin, flight),
        }
        if figures:
            from dnfsim import plots

            plots.flight_figures(kin, flight, out)
    return summary


def fly_both(
    scenario: nav.Scenario, aircraft: str, observer=None
) -> tuple[nav.KinematicResult, FlightResult]:
    """The kinematic twin and the JSBSim flight of ``aircraft`` from the same start."""
    profile = load_profile(aircraft)
    kin = nav.simulate(scenario, observer=observer)
    try:
        flight = fly(scenario, profile)
    except FlightModelError as err:
        raise FlightModelError(f"{scenario.source}: flying {aircraft}: {err}") from None
    return kin, flight
