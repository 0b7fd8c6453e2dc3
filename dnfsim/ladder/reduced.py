r"""Rung 3 of the ladder, ``reduced:AIRCRAFT``: the envelope rung plus the closed-loop response
of the real aircraft (after Beard & McLain, *Small Unmanned Aircraft*, ch. 9).

The guidance adapter's references are flown by a reduced-order model of the aircraft with its
inner loop, integrated at :data:`SUBSTEPS` steps per guidance period:

.. math::

    \ddot\phi = \omega_b^2 (\phi_{ref} - \phi) - 2 \zeta_b \omega_b \dot\phi,
    \quad |\dot\phi| \le p_{max}; \qquad
    \dot\psi = g \tan\phi / V_a \quad \text{(the coordinated turn at the actual bank)};

    \dot\gamma_c = \mathrm{clip}((\mathrm{clip}(\gamma_{ref}) - \gamma_c) / dt,
    \pm \dot\gamma_{max}), \quad
    \dot\gamma = (\gamma_c - \gamma) / \tau_\gamma; \qquad
    \dot V_a = (V_{ref} - V_a) / \tau_V \ \text{clipped to}\
    g\,[\sin\gamma_{min}(V, \phi, h) - \sin\gamma,\ \sin\gamma_{max}(V, \phi, h) - \sin\gamma].

The last clip is the throttle: at full throttle the specific excess power holds the
sustained climb ``gamma_max`` at that airspeed, bank and altitude, so an aircraft asked to
climb steeper loses airspeed (and at idle it cannot descend steeper than ``gamma_min``
without gaining it). ``gamma_max`` comes from the profile's measured climb table where it
has one, else from the climb flown in the identification (a constant).

The parameters (:class:`ReducedParams`) are identified from JSBSim
(:mod:`dnfsim.ladder.identify`), not typed in.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from dnfsim.ladder.pointmass import fly_point_mass, start_state
from fdm_bridge.atmosphere import tas_per_cas
from fdm_bridge.flight_result import FlightResult
from fdm_bridge.guidance import G0_MPS2, Reference
from fdm_bridge.profile import AircraftProfile
from nav import Scenario
from nav.law import Law

SUBSTEPS = 3  # per guidance period: 60 Hz at a 20 Hz guidance rate, the inner loop's rate

ClimbLimits = Callable[[float, float, float], tuple[float, float]]


@dataclass(frozen=True)
class ReducedParams:
    """The identified closed-loop response (SI, rad)."""

    bank_omega_rps: float
    bank_zeta: float
    roll_rate_max_rps: float
    gamma_tau_s: float
    gamma_rate_max_rps: float
    airspeed_tau_s: float
    climb_max_rad: float  # sustained climb at full throttle (without a climb table)
    descent_max_rad: float  # sustained descent at idle (the profile's envelope)

    def limits(self, cas_mps: float, bank_rad: float, altitude_m: float) -> tuple[float, float]:
        """The constant climb limits (the signature of a climb table's lookup)."""
        return self.descent_max_rad, self.climb_max_rad


@dataclass(frozen=True)
class ReducedLimits:
    """What bounds the model's flight-path angle at (calibrated airspeed, bank, altitude):
    ``command``, what the inner loop clips its gamma command to, and ``energy``, the
    sustained climb and descent at the throttle's stops, which bound the airspeed change."""

    command: ClimbLimits
    energy: ClimbLimits


def reduced_limits(
    profile: AircraftProfile, autopilot: str, params: ReducedParams
) -> ReducedLimits:
    """The limits of ``profile`` flown by ``autopilot``: the command clip of
    :func:`fdm_bridge.flight.climb_limits_of`; the energy limits of its measured climb
    table, else the identified constant climb."""
    from fdm_bridge.flight import climb_limits_of

    table = profile.climb_table
    return ReducedLimits(
        climb_limits_of(profile, autopilot), table.limits if table else params.limits
    )


class ReducedVehicle:
    """The rung's point mass (see the module docstring)."""

    def __init__(
        self,
        params: ReducedParams,
        limits: ReducedLimits,
        p_ned_m: list[float],
        heading: float,
        gamma_air: float,
        airspeed: float,
        bank: float,
    ):
        self.params, self.limits = params, limits
        self.p_ned_m = list(p_ned_m)
        self.heading, self.gamma_air, self.airspeed, self.bank = heading, gamma_air, airspeed, bank
        self.bank_rate = 0.0
        self.gamma_cmd = gamma_air
        self.saturated = False

    def advance(
        self, ref: Reference, h: float, wind: tuple[float, float, float], altitude_m: float
    ) -> None:
        step_response(
            self,
            ref.gamma_rad,
            ref.bank_rad,
            ref.airspeed_mps,
            h,
            altitude_m,
            wind,
            1.0 / tas_per_cas(altitude_m),
        )


def step_response(
    v: ReducedVehicle,
    gamma_ref: float,
    bank_ref: float,
    airspeed_ref: float,
    h: float,
    altitude_m: float,
    wind=(0.0, 0.0, 0.0),
    cas_per_tas: float = 1.0,
) -> None:
    """Advance ``v`` over ``h`` s holding the references (:data:`SUBSTEPS` semi-implicit Euler
    steps of the module docstring's equations)."""
    p = v.params
    dt = h / SUBSTEPS
    w2, damp = p.bank_omega_rps**2, 2.0 * p.bank_zeta * p.bank_omega_rps
    saturated = False
    for _ in range(SUBSTEPS):
        accel = w2 * (bank_ref - v.bank) - damp * v.bank_rate
        rate = v.bank_rate + accel * dt
        v.bank_rate = max(-p.roll_rate_max_rps, min(p.roll_rate_max_rps, rate))
        v.bank += v.bank_rate * dt
        cas = v.airspeed * cas_per_tas
        slew = p.gamma_rate_max_rps * dt
        down, up = v.limits.command(cas, v.bank, altitude_m)
        wanted = max(-down, min(up, gamma_ref))
        v.gamma_cmd += max(-slew, min(slew, wanted - v.gamma_cmd))
        v.gamma_air += (v.gamma_cmd - v.gamma_air) * dt / p.gamma_tau_s
        descent, climb = v.limits.energy(cas, v.bank, altitude_m)
        sin_g = math.sin(v.gamma_air)
        lo, hi = G0_MPS2 * (-math.sin(descent) - sin_g), G0_MPS2 * (math.sin(climb) - sin_g)
        v_dot = (airspeed_ref - v.airspeed) / p.airspeed_tau_s
        if v_dot > hi or v_dot < lo:
            saturated = True
            v_dot = max(lo, min(hi, v_dot))
        v.airspeed += v_dot * dt
        psi_dot = G0_MPS2 * math.tan(v.bank) / max(v.airspeed, 1.0)
        v_h = v.airspeed * math.cos(v.gamma_air)
        v.heading += psi_dot * dt
        v.p_ned_m = [
            v.p_ned_m[0] + (v_h * math.cos(v.heading) + wind[0]) * dt,
            v.p_ned_m[1] + (v_h * math.sin(v.heading) + wind[1]) * dt,
            v.p_ned_m[2] + (-v.airspeed * math.sin(v.gamma_air) + wind[2]) * dt,
        ]
    v.saturated = saturated


def simulate_response(
    params: ReducedParams,
    limits: ReducedLimits,
    t: np.ndarray,
    reference: np.ndarray,
    start: tuple[float, float, float],
    altitude_m: float,
) -> np.ndarray:
    """The model's (N, 3) [bank, gamma, airspeed] at the samples ``t`` of a manoeuvre whose
    (N, >=3) references [gamma, bank, airspeed] are held from each sample to the next,
    starting at ``start`` = (bank, gamma, airspeed) (what identification fits)."""
    bank, gamma, airspeed = start
    v = ReducedVehicle(params, limits, [0.0, 0.0, 0.0], 0.0, gamma, airspeed, bank)
    cas_per_tas = 1.0 / tas_per_cas(altitude_m)
    out = np.empty((len(t), 3))
    for i in range(len(t)):
        out[i] = v.bank, v.gamma_air, v.airspeed
        if i + 1 < len(t):
            step_response(
                v,
                reference[i, 0],
                reference[i, 1],
                reference[i, 2],
                t[i + 1] - t[i],
                altitude_m,
                cas_per_tas=cas_per_tas,
            )
    return out


def fly_reduced(
    scenario: Scenario,
    profile: AircraftProfile,
    law: Law,
    params: ReducedParams,
    autopilot: str,
    observer=None,
) -> FlightResult:
    """Fly ``scenario`` on the reduced rung of ``profile`` with the parameters identified
    for ``autopilot``."""
    limits = reduced_limits(profile, autopilot, params)
    vehicle = ReducedVehicle(params, limits, **start_state(scenario, profile))
    return fly_point_mass(scenario, profile, vehicle, "reduced", law, observer)
