"""The closed loop: the DNF law on the JSBSim aircraft's own state at the guidance rate.

Every ``1 / guidance_rate_hz`` seconds: read the aircraft, evaluate the law (eq. 4) on
``[p / metres_per_unit, bank, gamma, course]``, translate the command
(:mod:`fdm_bridge.guidance`), write the references; the inner loop inside JSBSim flies
them between guidance steps. Each sample is packed flat (:data:`SAMPLE_FIELDS`, JSBSim
units); once per simulated second the pending samples become one SI block, which an observer
receives and the result's arrays are made of.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from operator import itemgetter

import numpy as np

from fdm_bridge.aircraft import RECORD_FIELDS, RECORD_TO_SI, Aircraft, InitialCondition
from fdm_bridge.flight_result import FlightResult, capture_settings
from fdm_bridge.frames import GeoReference
from fdm_bridge.guidance import GuidanceLimits, GuidanceSettings, Reference, translate
from fdm_bridge.profile import AircraftProfile
from nav import Command, Controller, DipolarNavigationFunction, Scenario, ScenarioError, wrap_angle
from nav.control import clamp
from nav.scenario import DEFAULT_FLIGHT_DURATION_S
from nav.simulate import chord_clearances, segment_clearances

SAMPLE_FIELDS: tuple[str, ...] = (
    RECORD_FIELDS + Command._fields + tuple(f"ref_{f}" for f in Reference._fields)
)
"""One guidance sample: the aircraft record, the law's command, the references and flags
(``ref_`` + the :class:`~fdm_bridge.guidance.Reference` fields)."""
SAMPLE_TO_SI = np.concatenate(
    [RECORD_TO_SI, np.ones(len(Command._fields) + len(Reference._fields))]
)
_COL = {name: i for i, name in enumerate(SAMPLE_FIELDS)}
assert len(_COL) == len(SAMPLE_FIELDS)  # the names are unique
_LAW = slice(len(RECORD_FIELDS), len(RECORD_FIELDS) + len(Command._fields))
_REF = slice(_LAW.stop, len(SAMPLE_FIELDS))
P_NED = slice(_COL["north_m"], _COL["down_m"] + 1)  # the NED position's columns of a sample
# margins on the clearance left after a chord check (the rounding of the travel sum and of
# the clearance itself): relative, and absolute in units
_SAFETY, _SAFETY_UNITS = 1.0 - 1e-9, 1e-9

FlightObserver = Callable[[np.ndarray], None]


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


def initial_condition(scenario: Scenario, profile: AircraftProfile) -> InitialCondition:
    """Where :func:`fly` starts ``scenario``: its start position, scaled, its azimuth as the
    course, and its elevation and bank clipped into the profile's sustained flight-path
    range and bank limit (:func:`start_clipping` says what was clipped)."""
    mpu = metres_per_unit(scenario, profile)
    env = profile.envelope
    bank, gamma, course = scenario.start_attitude
    return InitialCondition(
        ref=geo_reference(scenario, profile, mpu),
        p_ned_m=tuple(c * mpu for c in scenario.start_ned),
        course_rad=course,
        gamma_rad=clamp(gamma, -env.max_descent_gamma_rad, env.max_climb_gamma_rad),
        bank_rad=clamp(wrap_angle(bank), -env.max_bank_rad, env.max_bank_rad),
    )


def clearances(
    scenario: Scenario, mpu: float, p_ned_m: np.ndarray, previous: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Clearances (units) of the guidance steps ending at the rows of ``p_ned_m`` (N, 3):
    ``(N, m)`` to each obstacle over the chord from the previous row (from ``previous``, the
    sample before the first row, if given; else the first is a point), ``(N,)`` to the
    boundary. Bit for bit the numbers the loop decides collisions on."""
    centers, radii_sum, r_bound = scenario.workspace.chord_geometry()
    p = p_ned_m * (1.0 / mpu)
    before = np.concatenate([p[:1] if previous is None else previous * (1.0 / mpu), p[:-1]])
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    bound = r_bound - np.sqrt(x * x + y * y + z * z)
    return chord_clearances(before, p, centers, radii_sum), bound


def fly(
    scenario: Scenario,
    profile: AircraftProfile,
    observer: FlightObserver | None = None,
    aircraft: Aircraft | None = None,
) -> FlightResult:
    """Fly ``scenario`` on ``profile`` with the DNF law; returns the :class:`FlightResult`.

    Parameters
    ----------
    observer : called with each new block of samples, an ``(k, len(SAMPLE_FIELDS))`` SI
        array in :data:`SAMPLE_FIELDS` order: once per simulated second and with the last
        ones when the flight ends, also when it ends in an exception (a streaming log
        keeps everything flown). :func:`clearances` and :func:`flight_row` turn a block's
        rows into ``{FlightResult attribute: value}`` rows.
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
    law = Controller(DipolarNavigationFunction.from_scenario(scenario), scenario.control)
    own = aircraft is None
    ac = Aircraft(profile, autopilot=scenario.flight.autopilot) if own else aircraft
    blocks: list[np.ndarray] = []
    try:
        ac.start(initial_condition(scenario, profile))
        start_note = ac.start_note
        status, detail = _loop(scenario, profile, ac, law, mpu, blocks, observer)
    finally:
        if own:
            ac.close()
    samples = np.concatenate(blocks) if blocks else np.empty((0, len(SAMPLE_FIELDS)))
    return _to_result(scenario, profile, mpu, status, detail, samples, start_note)


def _loop(scenario, profile, ac, law, mpu, blocks, observer):
    """The guidance loop; appends the samples to ``blocks`` (and hands each block to
    ``observer``), returns (status, detail)."""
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
    block = max(1, round(fl.guidance_rate_hz))  # samples per observer call: 1 s
    centers, radii_sum, r_bound = scenario.workspace.chord_geometry()
    tx, ty, tz = scenario.target_ned
    capture_radius, hdg_tol, gam_tol = capture_settings(scenario, profile)
    capture2 = capture_radius**2
    psi_d = scenario.target_azimuth
    max_alpha, bank_limit = env.max_alpha_rad, env.upset_bank_rad
    nz_min, nz_max = env.min_load_factor, env.max_load_factor
    c, si = _COL, RECORD_TO_SI
    i_t, i_agl, i_wow, i_gear = c["t_s"], c["h_agl_m"], c["weight_on_wheels"], c["gear_force_n"]
    i_alpha, i_nz, i_phi, i_gamma = c["alpha_rad"], c["load_factor"], c["phi_rad"], c["gamma_rad"]
    i_chi, i_n = c["course_rad"], c["north_m"]
    i_tas, i_cas = c["airspeed_mps"], c["calibrated_airspeed_mps"]
    tas_si, cas_si = float(si[i_tas]), float(si[i_cas])
    gear_sign = math.copysign(1.0, si[i_gear])  # the SI gear force is positive on the ground
    record, set_refs, run = ac.raw_record, ac.set_references, ac.run
    pending: list = []  # flat samples of the current block (a list extends fastest)
    width = len(SAMPLE_FIELDS)
    block_len = block * width
    observed = 0  # blocks handed to the observer

    def emit() -> None:
        nonlocal observed
        n = len(pending) - len(pending) % width  # a sample cut short by Ctrl-C is dropped
        if n:
            flat = np.fromiter(pending, dtype=float, count=n)
            blocks.append(flat.reshape(-1, width) * SAMPLE_TO_SI)
        del pending[:]
        while observer is not None and observed < len(blocks):
            observed += 1
            observer(blocks[observed - 1])

    inv_mpu, isfinite, sqrt = 1.0 / mpu, math.isfinite, math.sqrt
    airspeed_ref = None
    status, detail = "timeout", f"duration {duration:g} s reached"
    prev = None
    clear = 0.0  # obstacle clearance certainly left: the last chord check less the travel since
    try:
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
            tas = rec[i_tas] * tas_si
            if airspeed_ref is None:
                airspeed_ref = tas  # the trimmed airspeed: the reference slews from there
            r = translate(cmd, course, tas, tas / max(rec[i_cas] * cas_si, 1.0), airspeed_ref,
                          settings)  # fmt: skip
            airspeed_ref = r[3]
            pending += rec
            pending += cmd
            pending += r
            if len(pending) >= block_len:
                emit()
            if prev is not None:
                dx, dy, dz = n[0] - prev[0], n[1] - prev[1], n[2] - prev[2]
                clear -= sqrt(dx * dx + dy * dy + dz * dz)
            if clear <= 0.0 and centers:  # the chord may reach an obstacle: check it
                chord = segment_clearances(prev or n, n, centers, radii_sum)
                clear = min(chord)
                if clear <= 0.0:
                    hit = next(j for j, v in enumerate(chord) if v <= 0.0)
                    status, detail = "collision", f"obstacles[{hit}]"
                    break
                clear = clear * _SAFETY - _SAFETY_UNITS
            prev = n
            if r_bound - sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]) <= 0.0:
                status, detail = "collision", "boundary"
                break
            if rec[i_agl] <= 0.0 or rec[i_wow] > 0.5 or rec[i_gear] * gear_sign > 0.0:
                status, detail = "ground", f"ground contact at t = {t:.2f} s"
                break
            if rec[i_alpha] > max_alpha:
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
            set_refs(r[0], r[1], r[2], r[3], False)
            run(steps)
    finally:
        emit()  # the rest, also when the flight ends in an exception
    return status, detail


# FlightResult attribute -> index (1-D) or indices (2-D) of its sample columns
_FROM_SAMPLE: dict[str, int | list[int]] = {
    attr: [_COL[c] for c in cols] if isinstance(cols, tuple) else _COL[cols]
    for attr, cols in {
        "t": "t_s",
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


# the same, as (attribute, getter of its value from a sample row) for flight_row
_ROW_GETTERS = tuple(
    (attr, itemgetter(i) if isinstance(i, int) else itemgetter(*i))
    for attr, i in _FROM_SAMPLE.items()
    if attr != "t"
)
assert all(isinstance(i, int) or len(i) > 1 for i in _FROM_SAMPLE.values())  # itemgetter(*i)


def flight_row(sample, clear_obs, clear_bound) -> dict:
    """One guidance sample (a row of an observer's block, and its :func:`clearances`) as
    ``{FlightResult attribute: value}``, the row a log streams."""
    row = {attr: get(sample) for attr, get in _ROW_GETTERS}
    refs = sample[_REF]
    row |= {
        "law": sample[_LAW],
        "references": refs[:5],
        "flags": refs[5:],
        "clearance_obstacles": clear_obs,
        "clearance_boundary": clear_bound,
    }
    return row


def _to_result(
    scenario, profile, mpu, status, detail, samples: np.ndarray, start_note: str | None
) -> FlightResult:
    clear_obs, clear_bound = clearances(scenario, mpu, samples[:, P_NED])
    refs = samples[:, _REF]
    return FlightResult(
        scenario=scenario,
        profile=profile,
        metres_per_unit=mpu,
        status=status,
        detail=detail,
        **{attr: samples[:, i] for attr, i in _FROM_SAMPLE.items()},
        law=samples[:, _LAW],
        references=refs[:, :5],
        flags=refs[:, 5:].astype(bool),
        clearance_obstacles=clear_obs,
        clearance_boundary=clear_bound,
        start_note=start_note,
    )
