"""The closed loop: the DNF law on the JSBSim aircraft's own state at the guidance rate.

Every ``1 / guidance_rate_hz`` seconds: read the aircraft, evaluate the law (eq. 4) on
``[p / metres_per_unit, bank, gamma, course]``, translate the command
(:mod:`fdm_bridge.guidance`), write the references; the inner loop inside JSBSim flies
them between guidance steps.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from fdm_bridge.aircraft import RECORD_FIELDS, Aircraft, InitialCondition
from fdm_bridge.errors import FlightModelError
from fdm_bridge.flight_result import FlightResult
from fdm_bridge.frames import GeoReference
from fdm_bridge.guidance import GuidanceLimits, law_state, translate
from fdm_bridge.profile import AircraftProfile
from nav import Controller, DipolarNavigationFunction, Scenario
from nav.simulate import segment_clearances

DEFAULT_DURATION_S = 600.0
UPSET_BANK_MARGIN_RAD = math.radians(30.0)
REF_LAT_RAD, REF_LON_RAD = math.radians(47.0), math.radians(8.0)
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
    )


def geo_reference(scenario: Scenario, profile: AircraftProfile, mpu: float) -> GeoReference:
    """The workspace centre, placed so that the start is at the profile's trim altitude."""
    return GeoReference(
        REF_LAT_RAD, REF_LON_RAD, profile.trim.altitude_m + scenario.start_ned[2] * mpu
    )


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
        ``observer(record, p_ned_m, command, reference, clear_obs, clear_bound)``
        (``record`` in :data:`fdm_bridge.aircraft.RECORD_FIELDS` order, the law's
        :class:`nav.Command`, the :class:`~fdm_bridge.guidance.Reference`); pass it to
        :func:`flight_row` for a ``{FlightResult attribute: value}`` row.
    aircraft : an :class:`Aircraft` of ``profile`` to reuse (a new one otherwise).

    Raises
    ------
    TrimError, FlightModelError
        The start cannot be trimmed, or JSBSim failed (a non-finite state is not an error:
        it ends the flight ``diverged``).
    """
    fl = scenario.flight
    mpu = fl.metres_per_unit or profile.metres_per_unit
    ref = geo_reference(scenario, profile, mpu)
    law = Controller(DipolarNavigationFunction.from_scenario(scenario), scenario.control)
    limits = limits_of(profile)
    env = profile.envelope
    k_phi3 = scenario.control.k_phi[2]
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
        rows = _loop(scenario, ac, law, limits, env, k_phi3, mpu, observer)
    finally:
        if own:
            ac.close()
    return _to_result(scenario, profile, mpu, *rows)


def _loop(scenario, ac, law, limits, env, k_phi3, mpu, observer):
    fl = scenario.flight
    steps = max(1, round(1.0 / (fl.guidance_rate_hz * ac.dt_s)))
    duration = fl.duration or DEFAULT_DURATION_S
    n_max = math.ceil(duration / (steps * ac.dt_s))
    ws = scenario.workspace
    centers = [tuple(o.center_ned) for o in ws.obstacles]
    radii_sum = [ws.vehicle_radius + o.radius for o in ws.obstacles]
    r_bound = ws.radius - ws.vehicle_radius
    target = scenario.target_ned
    capture = fl.capture_radius
    psi_d = scenario.target_azimuth
    hdg_tol, gam_tol = math.radians(fl.heading_tolerance_deg), math.radians(fl.gamma_tolerance_deg)
    bank_limit = env.max_bank_rad + UPSET_BANK_MARGIN_RAD
    c = _COL
    rows: list[tuple] = []
    status, detail = "timeout", f"duration {duration:g} s reached"
    prev = None
    for i in range(n_max + 1):
        rec = ac.record_vector()
        n_m, e_m, d_m, bank, gamma, course, tas = ac.state_vector()
        n = law_state((n_m, e_m, d_m), bank, gamma, course, mpu)
        if not all(math.isfinite(v) for v in n):
            status, detail = "diverged", f"non-finite aircraft state at t = {rec[c['t_s']]:.2f} s"
            break
        cmd = law(n)
        r = translate(cmd, course, tas, mpu, k_phi3, limits, fl.bank)
        clear_obs = segment_clearances(prev or n, n, centers, radii_sum)
        clear_bound = r_bound - math.sqrt(n[0] ** 2 + n[1] ** 2 + n[2] ** 2)
        rows.append((rec, (n_m, e_m, d_m), cmd, r, clear_obs, clear_bound))
        if observer is not None:
            observer(rec, (n_m, e_m, d_m), cmd, r, clear_obs, clear_bound)
        prev = n
        t = rec[c["t_s"]]
        hit = [j for j, v in enumerate(clear_obs) if v <= 0.0]
        if hit or clear_bound <= 0.0:
            status = "collision"
            detail = f"obstacles[{hit[0]}]" if hit else "boundary"
            break
        if (
            rec[c["h_agl_m"]] <= 0.0
            or rec[c["weight_on_wheels"]] > 0.5
            or rec[c["gear_force_n"]] > 0
        ):
            status, detail = "ground", f"ground contact at t = {t:.2f} s"
            break
        if rec[c["alpha_rad"]] > env.max_alpha_rad:
            status = "stall"
            detail = f"alpha {math.degrees(rec[c['alpha_rad']]):.1f} deg at t = {t:.2f} s"
            break
        nz = rec[c["load_factor"]]
        if nz > env.max_load_factor or nz < -1.0 or abs(bank) > bank_limit:
            status = "upset"
            detail = f"n_z {nz:.2f} g, bank {math.degrees(bank):.0f} deg at t = {t:.2f} s"
            break
        if math.dist(n[:3], target) <= capture:
            hdg = abs(math.remainder(course - psi_d, math.tau))
            aligned = hdg <= hdg_tol and abs(gamma) <= gam_tol
            status = "arrived" if aligned else "captured"
            detail = (
                f"entered the {capture:g}-unit sphere at t = {t:.2f} s with heading error "
                f"{math.degrees(hdg):.1f} deg, gamma {math.degrees(gamma):.1f} deg"
            )
            break
        if i == n_max:
            break
        ac.set_references(r.course_rad, r.gamma_rad, r.bank_rad, r.airspeed_mps, False)
        try:
            ac.run(steps)
        except FlightModelError as err:
            if "non-finite" not in str(err):
                raise
            status, detail = "diverged", str(err)
            break
    return status, detail, rows


def flight_row(rec, p_ned_m, cmd, r, clear_obs, clear_bound) -> dict:
    """One guidance sample as ``{FlightResult attribute: row}`` (also what a log streams)."""
    c = _COL
    return {
        "p_ned_m": p_ned_m,
        "geodetic": (rec[c["lat_rad"]], rec[c["lon_rad"]], rec[c["h_msl_m"]]),
        "h_agl_m": rec[c["h_agl_m"]],
        "euler_rad": (rec[c["phi_rad"]], rec[c["theta_rad"]], rec[c["psi_rad"]]),
        "course_rad": rec[c["course_rad"]],
        "gamma_rad": rec[c["gamma_rad"]],
        "v_ned_mps": (rec[c["v_north_mps"]], rec[c["v_east_mps"]], rec[c["v_down_mps"]]),
        "airspeed_mps": (rec[c["airspeed_mps"]], rec[c["calibrated_airspeed_mps"]]),
        "alpha_rad": rec[c["alpha_rad"]],
        "beta_rad": rec[c["beta_rad"]],
        "pqr_rps": (rec[c["p_rps"]], rec[c["q_rps"]], rec[c["r_rps"]]),
        "load_factor": rec[c["load_factor"]],
        "surfaces": (rec[c["aileron"]], rec[c["elevator"]], rec[c["rudder"]], rec[c["throttle"]]),
        "law": tuple(cmd),
        "references": tuple(r[:5]),
        "flags": tuple(float(f) for f in r[5:]),
        "clearance_obstacles": clear_obs,
        "clearance_boundary": clear_bound,
    }


def _to_result(scenario, profile, mpu, status, detail, rows) -> FlightResult:
    rec = np.array([r[0] for r in rows])
    c = _COL

    def col(*names):
        return rec[:, [c[name] for name in names]]

    refs = np.array([r[3][:5] for r in rows])
    return FlightResult(
        scenario=scenario,
        profile=profile,
        metres_per_unit=mpu,
        status=status,
        detail=detail,
        t=rec[:, c["t_s"]],
        p_ned_m=np.array([r[1] for r in rows]),
        geodetic=col("lat_rad", "lon_rad", "h_msl_m"),
        h_agl_m=rec[:, c["h_agl_m"]],
        euler_rad=col("phi_rad", "theta_rad", "psi_rad"),
        course_rad=rec[:, c["course_rad"]],
        gamma_rad=rec[:, c["gamma_rad"]],
        v_ned_mps=col("v_north_mps", "v_east_mps", "v_down_mps"),
        airspeed_mps=col("airspeed_mps", "calibrated_airspeed_mps"),
        alpha_rad=rec[:, c["alpha_rad"]],
        beta_rad=rec[:, c["beta_rad"]],
        pqr_rps=col("p_rps", "q_rps", "r_rps"),
        load_factor=rec[:, c["load_factor"]],
        surfaces=col("aileron", "elevator", "rudder", "throttle"),
        law=np.array([r[2] for r in rows]),
        references=refs,
        flags=np.array([r[3][5:] for r in rows], dtype=bool),
        clearance_obstacles=np.array([r[4] for r in rows]).reshape(len(rows), -1),
        clearance_boundary=np.array([r[5] for r in rows]),
    )
