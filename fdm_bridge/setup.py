"""The one resolved set-up of a case: everything a run derives from its scenario and
profile, built once (:meth:`Setup.of`), frozen, stored on every result and written into the
log's metadata. Nothing downstream derives it again.

A run without an aircraft (``dnfsim kinematic``) has no scale unless the scenario gives
``flight.metres_per_unit``, no geodetic reference, no initial condition and no vehicle.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from fdm_bridge.atmosphere import tas_per_cas
from fdm_bridge.frames import GeoReference
from fdm_bridge.guidance import G0_MPS2, ClimbLimits, GuidanceLimits, GuidanceSettings
from fdm_bridge.profile import AircraftProfile, check_guidance_rate, gamma_tolerance
from fdm_bridge.profile_types import SafetyDefaults
from fdm_bridge.trim import InitialCondition
from nav import Scenario, ScenarioError, wrap_angle
from nav.control import clamp
from nav.environment import derive_seed
from nav.finish import FinishLine, finish_line
from nav.law import Law, VehicleLimits, make_law
from nav.safe_law import safe_law
from nav.scenario import DEFAULT_FLIGHT_DURATION_S
from nav.sensors import PERFECT, ErrorBound, Sensors, error_bound

DEFAULT_MARGIN = 2.0  # units: the safety margin of a profile without [safety] margin_m


@dataclass(frozen=True)
class Setup:
    """The resolved set-up of one case (see the module docstring).

    Attributes
    ----------
    scenario, profile : what is flown, on which aircraft (``None``: the kinematic model
        alone).
    law : the law's name (a built-in or ``FILE.py:OBJECT``).
    metres_per_unit : the workspace scale, m/unit (``None`` without an aircraft and without
        ``flight.metres_per_unit``).
    geo_reference : the workspace centre (the start at the profile's trim altitude).
    initial_condition : where the aircraft models start (:func:`initial_condition`).
    finish : the finish line of every model (:mod:`nav.finish`).
    duration : how long every model of the run may fly, s: ``[flight] duration`` (600 s when
        not given) with an aircraft, ``[simulation] duration`` without.
    vehicle : what a law may know of the aircraft (:class:`nav.law.VehicleLimits`), given
        to the aircraft models' law; the kinematic model's law gets ``None`` in every
        command (the paper's unconstrained vehicle).
    wind_units : the steady wind in units/s (``None``: calm, or no scale).
    sensor_seed : the sensors' noise seed (``None``: perfect sensors).
    autopilot : the inner loop of the JSBSim flight (``None`` without an aircraft).
    """

    scenario: Scenario
    profile: AircraftProfile | None
    law: str
    metres_per_unit: float | None
    geo_reference: GeoReference | None
    initial_condition: InitialCondition | None
    finish: FinishLine
    duration: float
    vehicle: VehicleLimits | None
    wind_units: tuple[float, float, float] | None
    sensor_seed: int | None
    autopilot: str | None

    @classmethod
    def of(cls, scenario: Scenario, profile: AircraftProfile | None = None,
           law: str | None = None) -> Setup:  # fmt: skip
        """Resolve ``scenario`` on ``profile`` (``None``: the kinematic model alone)."""
        env, params = scenario.environment, scenario.sensors
        if profile is None:
            mpu = scenario.flight.metres_per_unit
            ref = ic = vehicle = autopilot = None
            finish = finish_line(scenario)
            duration = scenario.simulation.duration
        else:
            mpu = scenario.flight.metres_per_unit or profile.metres_per_unit
            ref = geo_reference(scenario, profile, mpu)
            ic = initial_condition(scenario, profile, mpu, ref)
            cap = profile.capture
            finish = finish_line(
                scenario, cap.radius, cap.heading_tolerance_rad, gamma_tolerance(profile)
            )
            duration = scenario.flight.duration or DEFAULT_FLIGHT_DURATION_S
            vehicle = vehicle_limits(profile, mpu)
            autopilot = profile.autopilot_settings.kind
        if (env.has_wind or params.enabled) and not mpu:
            raise ScenarioError(
                f"{scenario.source}: flight.metres_per_unit: a kinematic run in wind or with "
                "sensor errors needs the workspace scale (metres per unit) to convert m/s and m"
            )
        seed = None
        if params.enabled:
            seed = params.seed if params.seed is not None else derive_seed(scenario.seed, "sensors")
        return cls(
            scenario=scenario,
            profile=profile,
            law=law or scenario.law,
            metres_per_unit=mpu,
            geo_reference=ref,
            initial_condition=ic,
            finish=finish,
            duration=duration,
            vehicle=vehicle,
            wind_units=tuple(w / mpu for w in env.wind_ned_mps) if env.has_wind else None,
            sensor_seed=seed,
            autopilot=autopilot,
        )

    def sensors(self, period_s: float) -> Sensors | None:
        """A fresh sensor model for a law sampled every ``period_s`` (``None``: perfect)."""
        if self.sensor_seed is None or not self.metres_per_unit:
            return None
        return Sensors(self.scenario.sensors, period_s, self.metres_per_unit, self.sensor_seed)

    @property
    def sensing_bound(self) -> ErrorBound:
        """The sensing error the safety layer allows for (:func:`nav.sensors.error_bound` of
        ``[sensors]``; zero with perfect sensors: docs/safety.md)."""
        if self.sensor_seed is None or not self.metres_per_unit:
            return PERFECT
        return error_bound(self.scenario.sensors, self.metres_per_unit)

    @property
    def safety_margin(self) -> float:
        """The safety layer's margin, units: the scenario's ``[control] safety_margin``, else
        the profile's ``[safety] margin_m`` over the scale, else 2 units."""
        s, profile, mpu = self.scenario.safety, self.profile, self.metres_per_unit
        if s.margin is not None:
            return s.margin
        margin_m = None if profile is None else profile.safety.margin_m
        return DEFAULT_MARGIN if margin_m is None or not mpu else margin_m / mpu

    @property
    def safety_turn_lag_s(self) -> float:
        """The safety layer's turn lag, s: the scenario's, else the profile's."""
        s, profile = self.scenario.safety, self.profile
        if s.turn_lag_s is not None:
            return s.turn_lag_s
        return profile.safety.turn_lag_s if profile is not None else SafetyDefaults.turn_lag_s

    def make_law(self, name: str | None = None, kind: str = "jsbsim") -> Law:
        """The law ``name`` (default: the set-up's) made for this case's vehicle, flown by
        the model ``kind``; with ``[control] safety = "backup"`` and a vehicle (an
        aircraft's models) flown under the runtime safety layer (:func:`nav.safe_law.safe_law`:
        the guidance period, the ground at sea level, the steady wind, the margin and the
        turn lag of :attr:`safety_margin` and :attr:`safety_turn_lag_s` -- no lag on the
        ``envelope`` rung, which turns at once --, the cruise's true airspeed at the
        loiter's altitude and the sensors' :attr:`sensing_bound`). Without a vehicle (the
        kinematic model) the layer does not apply."""
        s, vehicle, mpu = self.scenario, self.vehicle, self.metres_per_unit
        law = make_law(name or self.law, s, vehicle)
        if s.safety.mode != "backup" or vehicle is None or self.geo_reference is None:
            return law
        h_ref = self.geo_reference.h_m
        return safe_law(
            law, s, vehicle, self.safety_margin,
            period=1.0 / s.flight.guidance_rate_hz,
            floor_down=self.geo_reference.h_m / mpu,
            wind_units=self.wind_units or (0.0, 0.0, 0.0),
            g_units=self.profile.envelope.turn_efficiency * G0_MPS2 / mpu,
            turn_lag=0.0 if kind == "envelope" else self.safety_turn_lag_s,
            true_per_calibrated=lambda down: tas_per_cas(h_ref - down * mpu),
            sensing=self.sensing_bound,
        )  # fmt: skip

    def twin_start(self) -> tuple[float, ...] | None:
        """The kinematic twin's start: the scenario's (``None``), or with
        ``flight.twin_start = "flown"`` the aircraft's trimmed start."""
        ic = self.initial_condition
        if ic is None or self.scenario.flight.twin_start == "scenario":
            return None
        p = [c / self.metres_per_unit for c in ic.p_ned_m]
        return (*p, ic.bank_rad, ic.gamma_rad, ic.course_rad)

    def as_dict(self) -> dict:
        """The set-up for the log's metadata (JSON)."""
        ref, ic = self.geo_reference, self.initial_condition
        return {
            "aircraft": None if self.profile is None else self.profile.name,
            "law": self.law,
            "metres_per_unit": self.metres_per_unit,
            "geo_reference": None if ref is None else [ref.lat_rad, ref.lon_rad, ref.h_m],
            "initial_condition": None
            if ic is None
            else {
                "p_ned_m": list(ic.p_ned_m),
                "course_rad": ic.course_rad,
                "gamma_rad": ic.gamma_rad,
                "bank_rad": ic.bank_rad,
                "wind_ned_mps": list(ic.wind_ned_mps),
            },
            "finish_line": dataclasses.asdict(self.finish),
            "duration_s": self.duration,
            "vehicle": None if self.vehicle is None else dataclasses.asdict(self.vehicle),
            "wind_units": None if self.wind_units is None else list(self.wind_units),
            "sensor_seed": self.sensor_seed,
            "autopilot": self.autopilot,
        }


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
        turn_efficiency=env.turn_efficiency,
    )


def geo_reference(scenario: Scenario, profile: AircraftProfile, mpu: float) -> GeoReference:
    """The workspace centre, placed so that the start is at the profile's trim altitude."""
    return GeoReference(h_m=profile.trim.altitude_m + scenario.start_ned[2] * mpu)


def initial_condition(scenario: Scenario, profile: AircraftProfile, mpu: float,
                      ref: GeoReference) -> InitialCondition:  # fmt: skip
    """Where the aircraft models start ``scenario``: its start position, scaled, its azimuth
    as the course over ground, its bank clipped into the bank limit and its elevation into
    the sustained flight-path range at the trim airspeed, that bank and the start's altitude
    (:func:`climb_limits_of`; :meth:`FlightResult.start_summary` says what was clipped), in
    the scenario's steady wind."""
    env = profile.envelope
    bank, gamma, course = scenario.start_attitude
    bank = clamp(wrap_angle(bank), -env.max_bank_rad, env.max_bank_rad)
    cas = profile.trim.calibrated_airspeed_kts * 1852.0 / 3600.0
    limits = climb_limits_of(profile, profile.autopilot_settings.kind)
    descent, climb = limits(cas, bank, ref.h_m - scenario.start_ned[2] * mpu)
    return InitialCondition(
        ref=ref,
        p_ned_m=tuple(c * mpu for c in scenario.start_ned),
        course_rad=course,
        gamma_rad=clamp(gamma, -descent, climb),
        bank_rad=bank,
        wind_ned_mps=scenario.environment.wind_ned_mps,
    )


def vehicle_limits(profile: AircraftProfile, mpu: float) -> VehicleLimits:
    """What a law may know of the aircraft (:class:`nav.law.VehicleLimits`), in units."""
    lim = limits_of(profile)
    cruise = lim.cruise_airspeed_mps
    rate = min(lim.g_tan_max_bank / cruise, lim.max_turn_rate_rps)
    descent, climb = climb_limits_of(profile, profile.autopilot_settings.kind)(
        cruise, 0.0, profile.trim.altitude_m
    )  # at cruise, wings level, at the trim altitude
    return VehicleLimits(
        floor_speed=lim.floor_airspeed_mps / mpu,
        cruise_speed=cruise / mpu,
        max_turn_rate=rate,
        min_turn_radius=cruise / rate / mpu,
        max_climb=climb,
        max_descent=descent,
    )


def climb_limits_of(profile: AircraftProfile, autopilot: str) -> ClimbLimits:
    """The sustained flight-path range at (calibrated airspeed, bank, altitude) that the
    guidance adapter clips to, and the inner loop itself: for TECS on a profile with a
    measured climb table, the table's climb less the autopilot's ``climb_margin`` (the
    throttle keeps some authority) and its descent, within the envelope's constants; else
    the envelope's constants (the classic loop's clip)."""
    env = profile.envelope
    climb, descent = env.max_climb_gamma_rad, env.max_descent_gamma_rad
    table = profile.climb_table
    if table is None or autopilot != "tecs":
        return lambda cas, bank, h: (descent, climb)
    margin = profile.autopilot_settings.climb_margin_rad
    lookup = table.limits

    def limits(cas: float, bank: float, h: float) -> tuple[float, float]:
        down, up = lookup(cas, bank, h)
        down = min(down, descent)
        return down, max(min(up - margin, climb), -down)

    return limits


def guidance_settings(setup: Setup, dt_s: float) -> GuidanceSettings:
    """The adapter's settings for the aircraft models of ``setup`` at guidance period
    ``dt_s``."""
    scenario, profile = setup.scenario, setup.profile
    return GuidanceSettings(
        limits_of(profile),
        setup.metres_per_unit,
        scenario.control.k_phi[2],
        dt_s,
        scenario.flight.bank,
        scenario.flight.lateral,
        climb_limits_of(profile, setup.autopilot),
    )


def guidance_period(scenario: Scenario, dt_s: float) -> tuple[int, float]:
    """JSBSim steps per guidance sample and the guidance period; raises unless the guidance
    rate divides the simulation rate ``1 / dt_s``
    (:func:`fdm_bridge.profile.check_guidance_rate`)."""
    check_guidance_rate(scenario, 1.0 / dt_s)
    steps = round(1.0 / (scenario.flight.guidance_rate_hz * dt_s))
    return steps, steps * dt_s
