"""One run of one model on one scenario, with its outputs: the layer the CLI and batches call."""

from __future__ import annotations

from pathlib import Path

import nav
from dnfsim.compare import closed_loop_summary
from dnfsim.jsonio import write_json
from dnfsim.log.live import LiveOptions
from dnfsim.log.proc import BackgroundRunLog, open_log
from dnfsim.log.writer import RunLog
from fdm_bridge import AircraftProfile, FlightModelError, load_profile
from fdm_bridge.flight import fly, geo_reference, metres_per_unit
from fdm_bridge.flight_result import FlightResult

MODELS_HELP = '"kinematic" or "jsbsim:AIRCRAFT" (e.g. "jsbsim:c172p")'


def run_case(
    scenario: nav.Scenario,
    model: str,
    out_dir: str | Path,
    *,
    log: bool = True,
    log_every: int = 1,
    figures: bool = False,
    live: LiveOptions | None = None,
) -> dict:
    """Run ``model`` on ``scenario``, write ``out_dir/summary.json`` (and ``run.mcap``).

    Parameters
    ----------
    scenario : the scenario (already validated).
    model : ``"kinematic"`` or ``"jsbsim:AIRCRAFT"`` (a profile name or a .toml path).
    out_dir : created if missing.
    log : stream the samples of every model to ``run.mcap``.
    log_every : log every N-th sample (and always the last).
    figures : draw the PNG figures too.
    live : also serve the run to Foxglove over WebSocket, paced (:mod:`dnfsim.log.live`);
        needs ``log``. After the run the server keeps serving until
        :func:`dnfsim.log.live.serve_until_interrupted` (or the process's end) stops it.

    Returns
    -------
    The summary dict written to ``summary.json``. For a JSBSim model it has the sections
    ``kinematic``, ``jsbsim`` and ``comparison``.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    profile = None
    if model.startswith("jsbsim:"):
        profile = load_profile(model.removeprefix("jsbsim:"))
    elif model != "kinematic":
        raise nav.InputError(f"model: unknown model {model!r} (expected {MODELS_HELP})")
    if live is not None and not log:
        raise nav.InputError("--live: needs the log (drop --no-log)")
    if log:
        params = {"model": model}
        text = None
        if profile is not None:
            mpu = metres_per_unit(scenario, profile)
            ref = geo_reference(scenario, profile, mpu)
            params |= {
                "aircraft": profile.name,
                "metres_per_unit": mpu,
                "geo_reference": [ref.lat_rad, ref.lon_rad, ref.h_m],  # the workspace centre
            }
            text = Path(profile.source).read_text()
        with open_log(out / "run.mcap", scenario, parameters=params, aircraft_profile=text,
                      decimation=log_every, live=live) as rl:  # fmt: skip
            kin, flight = _run(scenario, profile, rl)
            summary = _summary(kin, flight)
            rl.finish(summary)
    else:
        kin, flight = _run(scenario, profile, None)
        summary = _summary(kin, flight)
    write_json(out / "summary.json", summary)
    if figures:
        from dnfsim import plots

        if flight is None:
            plots.kinematic_figures(kin, out)
        else:
            plots.flight_figures(kin, flight, out)
    return summary


def _summary(kin: nav.KinematicResult, flight: FlightResult | None) -> dict:
    return kin.summary() if flight is None else closed_loop_summary(kin, flight)


def _run(
    scenario: nav.Scenario,
    profile: AircraftProfile | None,
    run_log: RunLog | BackgroundRunLog | None,
) -> tuple[nav.KinematicResult, FlightResult | None]:
    """The kinematic twin, then (with a profile) the JSBSim flight from the same start."""
    kin = nav.simulate(scenario, observer=None if run_log is None else run_log.kinematic_observer())
    if run_log is not None:
        run_log.end("kinematic", kin.status, kin.detail)
    if profile is None:
        return kin, None
    mpu = metres_per_unit(scenario, profile)
    observer = None if run_log is None else run_log.flight_observer(mpu)
    try:
        flight = fly(scenario, profile, observer=observer)
    except FlightModelError as err:
        raise FlightModelError(f"{scenario.source}: flying {profile.name}: {err}") from None
    if run_log is not None:
        run_log.end("jsbsim", flight.status, flight.detail)
    return kin, flight
