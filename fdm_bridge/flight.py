"""The closed loop: the DNF law on the JSBSim aircraft's own state at the guidance rate.

Every ``1 / guidance_rate_hz`` seconds: read the aircraft, evaluate the law (eq. 4) on
``[p / metres_per_unit, bank, gamma, course]``, translate the command
(:mod:`fdm_bridge.guidance`), write the references; the inner loop inside JSBSim flies
them between guidance steps.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from itertools import chain

import numpy as np

from fdm_bridge.aircraft import RECORD_FIELDS, Aircraft, InitialCondition
from fdm_bridge.flight_result import FlightResult, capture_settings
from fdm_bridge.frames import GeoReference
from fdm_bridge.guidance import GuidanceLimits, GuidanceSettings, Reference, translate
from fdm_bridge.profile import AircraftProfile
from nav import Command, Controller, DipolarNavigationFunction, Scenario, ScenarioError
from nav.scenario import DEFAULT_FLIGHT_DURATION_S
from nav.simulate import segment_clearances

_COL = {name: i for i, name in enumerate(RECORD_FIELDS)}

FlightObserver = Callable[..., None]


def limits_of(profile: AircraftProfile) -> GuidanceLimits:
    """The adapter's limits from a profile's envelope."""
    env = profile.envelope
    return GuidanceLimits(
        min_airspeed_mps=env.min_airspeed_mps,
        max_airspeed_mps=env.max_airspeed_mps,
        max_bank_rad=env.max_bank_rad,
        max_climb_gamma_rad=env.max_climb_gamma_rad,
        max_descent_gamma_rad=env.max_descent_gamma_rad,
        max_turn_rate_rps=env.max_turn_rate_rps,
        cruise_airspeed_mps=env.cruise_airspeed_mps,
        airspeed_rate_mps2=profile.actuators.airspeed_ref_rate_mps2,
    )


def metres_per_unit(scenario: Scenario, profile: AircraftProfile) -> float:
    """The workspace scale of a flight: the scenario's ``[flight]`` value, else the profile's."""
    return scenario.flight.metres_per_unit or profile.metres_per_unit


def geo_reference(scenario: Scenario, profile: AircraftProfile, mpu: float) -> GeoReference:
    """The workspace centre, placed so that the start is at the profile's trim altitude."""
    return GeoReference(h_m=profile.trim.altitude_m + scenario.start_ned[2] * mpu)


def fly(
    scenario: Scenario,
    profile: AircraftProfile,
    observer: FlightObserver | None = None,
    aircraft: Aircraft | None = None,
) -> FlightResult:
    """Fly ``scenario`` on ``profile`` with the DNF law; returns the :class:`FlightResult`.

    Parameters
    ----------
    observer : called at every guidance sample as
        ``observer(record, command, reference, clear_obs, clear_bound)``
        (``record`` in :data:`fdm_bridge.aircraft.RECORD_FIELDS` order, the law's
        :class:`nav.Command`, the :class:`~fdm_bridge.guidance.Reference`); pass it to
        :func:`flight_row` for a ``{FlightResult attribute: value}`` row.
    aircraft : an :class:`Aircraft` of ``profile`` to reuse (a new one otherwise).

    Statuses: ``arrived`` / ``captured`` (first entry into the capture sphere, aligned or
    not), ``collision``, ``ground`` (h_agl <= 0, weight on wheels or gear load), ``stall``
    (alpha above the profile's max_alpha), ``upset`` (n_z outside the profile's
    [min_load_factor, max_load_factor] or |bank| beyond its upset_bank),
    ``diverged`` (non-finite state), ``timeout``.

    Raises
    ------
    TrimError, FlightModelError
        The start cannot be trimmed, or JSBSim failed (a non-finite state is not an error:
        it ends the flight ``diverged``).
    """
    mpu = metres_per_unit(scenario, profile)
    ref = geo_reference(scenario, profile, mpu)
    law = Controller(DipolarNavigationFunction.from_scenario(scenario), scenario.control)
    own = aircraft is None
    ac = Aircraft(profile) if own else aircraft
    try:
        ac.start(
            InitialCondition(
                ref=ref,
                p_ned_m=tuple(c * mpu for c in scenario.start_ned),
                course_rad=scenario.start_attitude[2],
                gamma_rad=scenario.start_attitude[1],
            )
        )
        rows = _loop(scenario, profile, ac, law, mpu, observer)
    finally:
        if own:
            ac.close()
    return _to_result(scenario, profile, mpu, *rows)


def _loop(scenario, profile, ac, law, mpu, observer):
    fl, env = scenario.flight, profile.envelope
    steps = round(1.0 / (fl.guidance_rate_hz * ac.dt_s))
    if steps < 1 or abs(steps * fl.guidance_rate_hz * ac.dt_s - 1.0) > 1e-9:
        sim_hz = 1.0 / ac.dt_s
        raise ScenarioError(
            f"{scenario.source}: flight.guidance_rate_hz: must divide the JSBSim rate "
            f"{sim_hz:g} Hz (e.g. 10, 20, 30, 40, 60), got {fl.guidance_rate_hz:g}"
        )
    settings = GuidanceSettings(
        limits_of(profile), mpu, scenario.control.k_phi[2], steps * ac.dt_s, fl.bank
    )
    duration = fl.duration or DEFAULT_FLIGHT_DURATION_S
    n_max = math.ceil(duration / (steps * ac.dt_s))
    ws = scenario.workspace
    centers = [tuple(o.center_ned) for o in ws.obstacles]
    radii_sum = [ws.vehicle_radius + o.radius for o in ws.obstacles]
    r_bound = ws.radius - ws.vehicle_radius
    tx, ty, tz = scenario.target_ned
    capture_radius, hdg_tol, gam_tol = capture_settings(scenario, profile)
    capture2 = capture_radius**2
    psi_d = scenario.target_azimuth
    bank_limit, nz_min, nz_max = env.upset_bank_rad, env.min_load_factor, env.max_load_factor
    c = _COL
    i_t, i_agl, i_wow, i_gear = c["t_s"], c["h_agl_m"], c["weight_on_wheels"], c["gear_force_n"]
    i_alpha, i_nz, i_phi, i_gamma = c["alpha_rad"], c["load_factor"], c["phi_rad"], c["gamma_rad"]
    i_chi, i_tas, i_cas, i_n = (
        c["course_rad"], c["airspeed_mps"], c["calibrated_airspeed_mps"], c["north_m"]
    )  # fmt: skip
    record, set_refs, run = ac.record_vector, ac.set_references, ac.run
    inv_mpu, isfinite = 1.0 / mpu, math.isfinite
    airspeed_ref = None
    rows: list[tuple] = []
    status, detail = "timeout", f"duration {duration:g} s reached"
    prev = None
    for i in range(n_max + 1):
        rec = record()
        t = rec[i_t]
        bank, gamma, course = rec[i_phi], rec[i_gamma], rec[i_chi]
        n = (
            rec[i_n] * inv_mpu,
            rec[i_n + 1] * inv_mpu,
            rec[i_n + 2] * inv_mpu,
            bank,
            gamma,
            course,
        )
        if not isfinite(sum(rec)):
            status, detail = "diverged", f"non-finite aircraft state at t = {t:.2f} s"
            break
        cmd = law(n)
        tas = rec[i_tas]
        if airspeed_ref is None:
            airspeed_ref = tas  # the trimmed airspeed: the reference slews from there
        r = translate(cmd, course, tas, tas / max(rec[i_cas], 1.0), airspeed_ref, settings)
        airspeed_ref = r.airspeed_mps
        clear_obs = segment_clearances(prev or n, n, centers, radii_sum)
        clear_bound = r_bound - math.sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2])
        rows.append((rec, cmd, r, clear_obs, clear_bound))
        if observer is not None:
            observer(rec, cmd, r, clear_obs, clear_bound)
        prev = n
        if clear_bound <= 0.0 or (clear_obs and min(clear_obs) <= 0.0):
            hit = [j for j, v in enumerate(clear_obs) if v <= 0.0]
            status = "collision"
            detail = f"obstacles[{hit[0]}]" if hit else "boundary"
            break
        if rec[i_agl] <= 0.0 or rec[i_wow] > 0.5 or rec[i_gear] > 0.0:
            status, detail = "ground", f"ground contact at t = {t:.2f} s"
            break
        if rec[i_alpha] > env.max_alpha_rad:
            status = "stall"
            detail = f"alpha {math.degrees(rec[i_alpha]):.1f} deg at t = {t:.2f} s"
            break
        nz = rec[i_nz]
        if not nz_min <= nz <= nz_max or abs(bank) > bank_limit:
            status = "upset"
            detail = f"n_z {nz:.2f} g, bank {math.degrees(bank):.0f} deg at t = {t:.2f} s"
            break
        dx, dy, dz = n[0] - tx, n[1] - ty, n[2] - tz
        if dx * dx + dy * dy + dz * dz <= capture2:
            hdg = abs(math.remainder(course - psi_d, math.tau))
            aligned = hdg <= hdg_tol and abs(gamma) <= gam_tol
            status = "arrived" if aligned else "captured"
            detail = (
                f"entered the {capture_radius:g}-unit sphere at t = {t:.2f} s with heading "
                f"error {math.degrees(hdg):.1f} deg, gamma {math.degrees(gamma):.1f} deg"
            )
            break
        if i == n_max:
            break
        set_refs(r.course_rad, r.gamma_rad, r.bank_rad, r.airspeed_mps, False)
        run(steps)
    return status, detail, rows


# FlightResult attribute -> index (1-D) or indices (2-D) of its record columns
_FROM_RECORD: dict[str, int | list[int]] = {
    attr: [_COL[c] for c in cols] if isinstance(cols, tuple) else _COL[cols]
    for attr, cols in {
        "p_ned_m": ("north_m", "east_m", "down_m"),
        "geodetic": ("lat_rad", "lon_rad", "h_msl_m"),
        "h_agl_m": "h_agl_m",
        "euler_rad": ("phi_rad", "theta_rad", "psi_rad"),
        "course_rad": "course_rad",
        "gamma_rad": "gamma_rad",
        "v_ned_mps": ("v_north_mps", "v_east_mps", "v_down_mps"),
        "airspeed_mps": ("airspeed_mps", "calibrated_airspeed_mps"),
        "alpha_rad": "alpha_rad",
        "beta_rad": "beta_rad",
        "pqr_rps": ("p_rps", "q_rps", "r_rps"),
        "load_factor": "load_factor",
        "surfaces": ("aileron", "elevator", "rudder", "throttle"),
    }.items()
}


def flight_row(rec, cmd, r, clear_obs, clear_bound) -> dict:
    """One guidance sample (the observer's arguments) as ``{FlightResult attribute: value}``,
    the row a log streams."""
    row = {
        attr: rec[i] if isinstance(i, int) else [rec[j] for j in i]
        for attr, i in _FROM_RECORD.items()
    }
    row |= {
        "law": cmd,
        "references": r[:5],
        "flags": [float(f) for f in r[5:]],
        "clearance_obstacles": clear_obs,
        "clearance_boundary": clear_bound,
    }
    return row


def _stack(rows, width: int) -> np.ndarray:
    """(len(rows), width) float array of equal-length float rows (bools become 0.0 / 1.0);
    one pass over the flattened values, about twice as fast as ``np.array(rows)``."""
    flat = np.fromiter(chain.from_iterable(rows), dtype=float, count=len(rows) * width)
    return flat.reshape(len(rows), width)


def _to_result(scenario, profile, mpu, status, detail, rows) -> FlightResult:
    recs, cmds, refs, clear_obs, clear_bound = zip(*rows, strict=True)
    rec = _stack(recs, len(RECORD_FIELDS))
    refs = _stack(refs, len(Reference._fields))
    return FlightResult(
        scenario=scenario,
        profile=profile,
        metres_per_unit=mpu,
        status=status,
        detail=detail,
        t=rec[:, _COL["t_s"]],
        **{attr: rec[:, i] for attr, i in _FROM_RECORD.items()},
        law=_stack(cmds, len(Command._fields)),
        references=refs[:, :5].astype(float),
        flags=refs[:, 5:].astype(bool),
        clearance_obstacles=np.array(clear_obs).reshape(len(rows), -1),
        clearance_boundary=np.array(clear_bound),
    )
