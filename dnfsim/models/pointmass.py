"""The point-mass rungs (``envelope``, ``reduced``) as vehicles of the one loop
(:mod:`nav.loop`): the same law, the same guidance adapter, the same sensors, finish
monitor and stop rule as the JSBSim flight (:func:`fdm_bridge.flight.fly`), on a vehicle
that is a point mass instead of JSBSim.

A point mass flies in the scenario's steady wind (gusts and turbulence are JSBSim's only:
the rungs isolate the envelope and the closed-loop response). Its state is the air-relative
flight (heading psi, flight-path angle through the air gamma_a, true airspeed V_a, bank);
the ground velocity is the air velocity plus the wind. It has no angle of attack, sideslip,
body rates or surfaces: those columns of its :class:`~fdm_bridge.flight_result.FlightResult`
are NaN. Each logs its own load factor (lift over weight: the envelope rung's coordinated
flight at its instant flight path, ``cos(gamma) / cos(bank)``; the reduced rung's lagged
one) and, where it models them, its angle of attack, throttle and pitch (the reduced rung:
``theta = gamma_a + alpha cos(bank)``, else the pitch is the flight-path angle): the
columns mean what JSBSim's mean.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Protocol

import numpy as np

from fdm_bridge.atmosphere import tas_per_cas
from fdm_bridge.flight import clearances
from fdm_bridge.flight_result import FlightResult, as_stored
from fdm_bridge.frames import ned_to_geodetic
from fdm_bridge.guidance import AirState, Guidance, Reference
from fdm_bridge.samples import BY_SOURCE, result_arrays
from fdm_bridge.setup import Setup, guidance_settings
from nav import Command
from nav.law import Law, law_name
from nav.loop import run, samples
from nav.monitor import FinishMonitor
from nav.safe_law import SafeLaw, measured_premise

ROW = (
    "t_s", "north_m", "east_m", "down_m", "phi_rad", "theta_rad", "psi_rad", "course_rad",
    "gamma_rad", "v_north_mps", "v_east_mps", "v_down_mps", "airspeed_mps",
    "calibrated_airspeed_mps", "load_factor", "alpha_rad", "throttle",
    *(c.name for c in BY_SOURCE["law"] + BY_SOURCE["reference"] + BY_SOURCE["sensed"]),
    "throttle_saturated", "safety_override",
)  # fmt: skip
"""The columns (:mod:`fdm_bridge.samples`) of a point mass's row: its state (the heading
where it points), its load factor, angle of attack and throttle (NaN where it has none),
the law's command, the
references, what it saw, its energy limit as the throttle's saturation, the safety layer's
override (:class:`nav.safe_law.SafeLaw`; 0 without it)."""
GUIDANCE_HZ = 20.0  # as JSBSim's flights by default: the rungs sample the law alike
NAN = math.nan


class PointMass(Protocol):
    """A point-mass vehicle: its state and how it flies the held references."""

    p_ned_m: list[float]
    heading: float
    gamma_air: float
    airspeed: float
    bank: float
    load_factor: float  # lift over weight
    alpha: float  # NaN where the model has none, as throttle
    throttle: float
    saturated: bool  # an energy limit bound during the last advance (the throttle's)

    def advance(
        self, ref: Reference, h: float, wind: tuple[float, float, float], altitude_m: float
    ) -> None: ...


def air_to_ground(
    heading: float, course: float, gamma: float, v_air: float, v_ground_h: float
) -> float:
    """Course rate over ground per heading rate through the air (the adapter's relation
    ``chi_dot = psi_dot V_a cos(gamma) cos(chi - psi) / V_gh``)."""
    from fdm_bridge.guidance import MIN_AIRSPEED_FOR_RATES_MPS, MIN_COS

    v_gh = max(v_ground_h, MIN_AIRSPEED_FOR_RATES_MPS)
    return (
        max(math.cos(gamma), MIN_COS)
        * max(math.cos(course - heading), MIN_COS)
        * (max(v_air, MIN_AIRSPEED_FOR_RATES_MPS) / v_gh)
    )


def ground_velocity(vehicle: PointMass, wind: tuple[float, float, float]) -> tuple[float, ...]:
    """The vehicle's velocity over ground, NED m/s."""
    v, g, psi = vehicle.airspeed, vehicle.gamma_air, vehicle.heading
    return (
        v * math.cos(g) * math.cos(psi) + wind[0],
        v * math.cos(g) * math.sin(psi) + wind[1],
        -v * math.sin(g) + wind[2],
    )


class PointMassVehicle:
    """A point mass as a vehicle of the one loop (:mod:`nav.loop`): its navigation state
    from its air-relative flight and the steady wind, the guidance adapter, the ground
    (sea level) as its one failure. Keeps its samples as rows."""

    def __init__(self, setup: Setup, mass: PointMass, period: float, law: Law):
        self.mass, self.period = mass, period
        self.safe = law if isinstance(law, SafeLaw) else None
        self.rate = setup.scenario.flight.guidance_rate_hz
        self.mpu, self.h_ref = setup.metres_per_unit, setup.geo_reference.h_m
        self.wind = setup.scenario.environment.wind_ned_mps
        self.guidance = Guidance(guidance_settings(setup, period))
        self.rows: list[tuple] = []
        self.divergence = ""

    def sample(self, i: int):
        mass, mpu = self.mass, self.mpu
        t = i / self.rate
        north, east, down = mass.p_ned_m
        v_n, v_e, v_d = ground_velocity(mass, self.wind)
        self.v_gh = v_gh = math.hypot(v_n, v_e)
        course = math.atan2(v_e, v_n) if v_gh > 0 else mass.heading
        gamma = math.atan2(-v_d, v_gh)
        n = (north / mpu, east / mpu, down / mpu, mass.bank, gamma, course)
        if not math.isfinite(sum(n)):
            self.divergence = f"non-finite state at t = {t:.2f} s"
            return None
        self.h_msl = self.h_ref - down
        self.ratio = tas_per_cas(self.h_msl)
        self.v_ned = (v_n, v_e, v_d)
        return t, n, mass.airspeed

    def command(self, t: float, n: tuple, cmd: Command, seen) -> None:
        mass, ratio = self.mass, self.ratio
        air = AirState(seen[5], mass.heading, seen[4], seen[3], seen[6], ratio, self.v_gh,
                       self.h_ref - seen[2] * self.mpu)  # fmt: skip
        self.r = r = self.guidance(cmd, air)
        tas, alpha = mass.airspeed, mass.alpha
        pitch = mass.gamma_air + (alpha * math.cos(mass.bank) if math.isfinite(alpha) else 0.0)
        self.rows.append(
            (t, *mass.p_ned_m, mass.bank, pitch, mass.heading, n[5], n[4], *self.v_ned,
             tas, tas / ratio, mass.load_factor, alpha, mass.throttle, *cmd, *r, *seen,
             mass.saturated,
             self.safe is not None and self.safe.last_overridden)
        )  # fmt: skip

    def failure(self, t: float) -> tuple[str, str] | None:
        if self.h_msl <= 0.0:
            return "ground", f"ground contact at t = {t:.2f} s"
        return None

    def done(self, t: float, n: tuple) -> bool:
        return False

    def advance(self, t: float) -> None:
        self.mass.advance(self.r, self.period, self.wind, self.h_msl)


def fly_point_mass(setup: Setup, mass: PointMass, kind: str, law: Law) -> FlightResult:
    """Fly ``setup`` with the point mass ``mass`` (already placed at the trimmed start)
    through the one loop; returns its :class:`FlightResult` of ``kind``."""
    scenario = setup.scenario
    period = 1.0 / scenario.flight.guidance_rate_hz
    vehicle = PointMassVehicle(setup, mass, period, law)
    monitor = FinishMonitor(setup.finish, scenario.target_ned, scenario.target_azimuth,
                            scenario.workspace.chord_geometry(), setup.duration)  # fmt: skip
    sensors = setup.sensors(period)
    run(vehicle, law, monitor, sensors, samples(setup.duration, vehicle.rate))
    result = _to_result(setup, kind, monitor.status, monitor.detail, vehicle.rows)
    return dataclasses.replace(
        result,
        law_name=law_name(law, scenario.law),
        safety_measured=measured_premise(law, result.n, result.sensed if sensors else None),
    )


def _to_result(setup: Setup, kind, status, detail, rows):
    """The result's arrays from the rows (:data:`ROW` columns): the schema's columns filled
    by name, NaN (flags False) where a point mass has nothing (beta, body rates, the
    control surfaces, the surface saturation; alpha and throttle on the envelope rung)."""
    scenario, mpu, wind = (
        setup.scenario,
        setup.metres_per_unit,
        setup.scenario.environment.wind_ned_mps,
    )
    m = len(rows)
    columns = dict(zip(ROW, np.array(rows, dtype=float).reshape(m, len(ROW)).T, strict=True))
    p = np.column_stack([columns["north_m"], columns["east_m"], columns["down_m"]])
    columns["lat_rad"], columns["lon_rad"], h = ned_to_geodetic(p, setup.geo_reference)
    columns["h_msl_m"] = columns["h_agl_m"] = h  # the ground is at sea level
    for name, value in zip(("wind_north_mps", "wind_east_mps", "wind_down_mps"), wind,
                           strict=True):  # fmt: skip
        columns[name] = np.full(m, float(value))
    for name in ("turbulence_north_mps", "turbulence_east_mps", "turbulence_down_mps"):
        columns[name] = np.zeros(m)
    clear_obs, clear_bound = clearances(scenario, mpu, p)
    arrays = result_arrays(columns, m)
    arrays |= dict(clearance_obstacles=clear_obs, clearance_boundary=clear_bound)
    return FlightResult(
        scenario=scenario,
        profile=setup.profile,
        metres_per_unit=mpu,
        status=status,
        detail=detail,
        **as_stored(arrays),
        autopilot="none",
        finish=setup.finish,
        kind=kind,
        setup=setup,
    )


def start_state(setup: Setup) -> dict[str, float | list]:
    """The trimmed start a point mass takes (the JSBSim flight's, without its trim): the
    position, the course (the heading crabbed into the steady wind), the flight-path angle
    and bank clipped into the envelope, the trim calibrated airspeed as true airspeed."""
    ic, profile = setup.initial_condition, setup.profile
    h = setup.geo_reference.h_m - ic.p_ned_m[2]
    tas = profile.trim.calibrated_airspeed_kts * 1852.0 / 3600.0 * tas_per_cas(h)
    w_n, w_e, _ = ic.wind_ned_mps
    v_h = tas * math.cos(ic.gamma_rad)
    cross = -w_n * math.sin(ic.course_rad) + w_e * math.cos(ic.course_rad)
    heading = ic.course_rad - math.asin(max(-1.0, min(1.0, cross / v_h)))
    return {
        "p_ned_m": [float(c) for c in ic.p_ned_m],
        "heading": heading,
        "gamma_air": ic.gamma_rad,
        "airspeed": tas,
        "bank": ic.bank_rad,
    }
