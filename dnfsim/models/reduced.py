r"""Rung 3 of the ladder, ``reduced:AIRCRAFT``: the envelope rung plus the closed-loop response
of the real aircraft (after Beard & McLain, *Small Unmanned Aircraft*, ch. 9).

The guidance adapter's references are flown by a reduced-order model of the aircraft with its
inner loop, integrated at :data:`SUBSTEPS` steps per guidance period:

.. math::

    \tau_p \dddot\phi + \ddot\phi = \omega_b^2 (\phi_{ref} - \phi) + 2 \zeta_b \omega_b
    (\lambda \dot\phi_{ref} - \dot\phi), \quad |\dot\phi| \le p_{max}, \
    |\lambda \dot\phi_{ref}| \le p_{max};

    \dot\gamma_c = \mathrm{clip}((\mathrm{clip}(\gamma_{ref}) - \gamma_c) / dt,
    \pm \dot\gamma_{max}), \quad
    n_{cmd} = \frac{\cos\gamma + (V_a / g)(\gamma_c - \kappa |\dot\phi| - \gamma)
    / \tau_\gamma}{\cos\mu} + e - e_w,
    \quad \dot n = (n_{cmd} - n) / \tau_n, \quad n \in [n_{min}, \min(n_{max}, n_{stall})];

    e = c \left(\frac{1}{\cos\phi} - 1\right), \quad \dot e_w = (e - e_w) / \tau_w;

    \dot\gamma = \frac{g}{V_a} (n \cos\mu - \cos\gamma), \quad
    \dot\psi = \frac{g\, n \sin\mu}{V_a \cos\gamma}, \quad
    \tan\mu = \tan\phi - (1 - \eta) s, \quad \dot s = (\tan\phi - s) / \tau_\beta
    \ \text{but} \ s = \tan\phi \ \text{where} \ |\tan\phi| < |s|
    \quad \text{(the lift, tilted by } \mu \text{ at the actual bank)};

    \dot V_a = \frac{T - D(n, V_a, h)}{m} - g \sin\gamma, \quad
    T = \mathrm{clip}\bigl(D + m g \sin\gamma + m \dot V_d,\ T(\delta_{idle}),\
    T(\delta_{max})\bigr), \quad \dot V_d = (V_{ref} - V_a) / \tau_V

(the energy equation, with the drag polar and the thrust map of
:mod:`dnfsim.models.energy`, identified from JSBSim trims). The bank loop feeds forward the
share ``lambda`` of the reference's rate (guidance ramps the bank: a plain second order
lags a ramp by ``2 zeta / omega``), and its roll acceleration lags the loop's demand by
``tau_p`` (the aileron's actuator and the roll mode: 0.45 s into a 30 deg step JSBSim's
c172p is at 1.9 deg of bank, the second order without the lag at 3.4, with its 0.12 s at
2.7; ``tau_p = 0`` is the second order). The load factor ``n`` lags what the flight-path
loop asks by ``tau_n``, and the loop gives up ``kappa`` rad of flight path per rad/s of
roll rate: a turn entry tilts the lift before the elevator has added the load the bank
needs, so the path sags and the turn starts slower than the coordinated turn at that bank
(on the c172p, TECS: gamma fell from 3.3 to -0.3 deg within 2 s of a 44 deg bank, the
course rate 7.4 instead of 9.1 deg/s). The lift is tilted by ``mu``, ``tan(mu) = eta
tan(phi)``, the turn efficiency ``eta``: an aircraft whose loop does not coordinate the
turn slips, and the side force of the sideslip tilts the resultant less than the bank (the
f16, no rudder in its TECS: a steady turn at 15-45 deg of bank turns at 0.79 of ``g
tan(phi) / V`` with ``n_z`` 1.25 at 45 deg, ``1 / cos(mu)``; the c172p, J3Cub and t6texan2
at 0.98-1.01). The sideslip takes time to build: ``s`` lags ``tan(phi)`` by
``tau_beta``, so a slipping aircraft's turn starts at the coordinated rate and tends to
``eta`` of it (``tau_beta = 0``: at once); a bank that falls takes its sideslip with it
(the f16's course, after the roll-out of a 45 deg turn, fell back under 1 deg where one
lag for both ways fell back 3 deg). A loop whose compensation for the bank asks the
lift of ``1 / cos(phi)`` where the slipping turn needs ``1 / cos(mu)`` adds the excess
``e``, ``c`` per ``1 / cos(phi) - 1``, until its integrator has taken it back (the
wash-out ``tau_w``): the f16's TECS, into a 45 deg step, turned at 1.2 times the
coordinated rate 1-3 s after the roll-in, its flight path rising to 2.6 deg, then at 0.71
after 8 s and at 0.78 after 30 s; ``c = 0``: no excess. With ``tau_n, kappa, c -> 0`` and
``eta = 1`` the equations are gamma first order with ``tau_gamma`` and the coordinated
turn ``psi_dot = g tan(phi) / V_a``. The load
is capped by the profile's envelope (``n_min``, ``n_max``) and by the stall, the lift
curve's C_L at the envelope's ``alpha_max``.

Inside the throttle's stops the inner loop delivers the acceleration it demands; at a stop
the energy equation decides: an aircraft asked to climb steeper than its excess power
sustains loses airspeed, and the induced drag of the rung's own load factor (a turn) is
paid from the same energy. Who pays for a missing energy depends on the inner loop. The
classic loop holds gamma with the elevator: the airspeed alone pays. TECS
(:mod:`fdm_bridge.autopilot.tecs`) clips its total energy-rate demand to what it believes is
sustained, its command clip (the climb table's climb less its margin; the envelope's
constants without a table), whatever the throttle could still give, and demands an
acceleration only from the energy left at that limit: ``Vdot_d`` within ``+-a_max`` and
within ``(2 - w) g max(sin(gamma_up) - sin(gamma_c), 0) + (w - 1) a_max`` (the mirror image
at the descent), with the loop's speed weight ``w`` (1, rising to 2 with the underspeed:
speed priority; the profile's ``[autopilot]`` thresholds and ``max_acceleration``). Where
the demand still exceeds the sustained climb (the lower of its clip and the energy model's
at the current load), its balance loop shares the deficit ``D = sin(gamma_c) + Vdot_d / g -
sin(gamma_max)``: the flight path takes ``w / 2`` of it, i.e. gamma tends to
``asin(sin(gamma_c) - w D / 2)``, the airspeed the rest.

The parameters (:class:`ReducedParams`) are identified from JSBSim
(:mod:`dnfsim.ladder.identify`), not typed in.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from dnfsim.models.energy import EnergyModel, climb_angles
from dnfsim.models.pointmass import fly_point_mass, start_state
from fdm_bridge.atmosphere import density_ratio
from fdm_bridge.flight_result import FlightResult
from fdm_bridge.guidance import G0_MPS2, Reference
from fdm_bridge.profile import AircraftProfile
from fdm_bridge.setup import Setup
from nav.law import Law

SUBSTEPS = 3  # per guidance period: 60 Hz at a 20 Hz guidance rate, the inner loop's rate
MIN_COS_BANK = 0.2  # the load asked at a bank beyond 78 deg is capped there

ClimbLimits = Callable[[float, float, float], tuple[float, float]]


@dataclass(frozen=True)
class ReducedParams:
    """The identified closed-loop response (SI, rad) and the energy model it flies on."""

    bank_omega_rps: float
    bank_zeta: float
    bank_lead: float  # the share of the reference's rate the bank loop feeds forward
    roll_rate_max_rps: float
    gamma_tau_s: float
    gamma_rate_max_rps: float
    airspeed_tau_s: float
    load_tau_s: float  # lag of the load factor behind the flight-path loop's demand
    turn_entry_s: float  # the flight path the loop gives up per bank rate (rad per rad/s)
    energy: EnergyModel
    turn_efficiency: float = 1.0  # tan(lift's tilt) / tan(bank); 1: the coordinated turn
    roll_lag_s: float = 0.0  # tau_p: the roll acceleration's lag behind the loop's demand
    slip_lag_s: float = 0.0  # tau_beta: how the sideslip builds after the bank; 0: at once
    turn_excess: float = 0.0  # c: the load added beyond the turn's, per (1 / cos(phi) - 1)
    excess_washout_s: float = 1.0  # tau_w: the wash-out of that excess load


@dataclass(frozen=True)
class ReducedLimits:
    """What bounds the model: ``command``, what the inner loop clips its gamma command to
    at (calibrated airspeed, bank, altitude); the energy model, whose throttle stops bound
    the airspeed change; the load factor ``[load_min, load_max]`` and the angle of attack
    ``alpha_max`` of the profile's envelope (the stall load)."""

    command: ClimbLimits
    energy: EnergyModel
    load_min: float
    load_max: float
    alpha_max_rad: float
    tecs: TecsEnergy | None = None
    """How TECS shares the energy (``None``: the classic loop, the airspeed pays)."""


@dataclass(frozen=True)
class TecsEnergy:
    """The structure of the TECS loop's demands (the profile's ``[autopilot]`` settings,
    not fitted): its acceleration limit, the load its gamma command slews at (the slew is
    at most ``g * gamma_slew_load_factor / V``: a fast aircraft slews slower than it was
    identified at) and its speed weight, ``speed_weight`` up to ``underspeed_start`` below
    the airspeed reference, 2 from ``underspeed_full``."""

    max_acceleration_mps2: float
    gamma_slew_load_factor: float
    speed_weight: float
    underspeed_start_mps: float
    underspeed_full_mps: float

    @classmethod
    def of(cls, profile: AircraftProfile) -> TecsEnergy:
        ap = profile.autopilot_settings
        return cls(
            ap.max_acceleration_mps2,
            ap.gamma_slew_load_factor,
            ap.speed_weight,
            ap.underspeed_start_mps,
            ap.underspeed_full_mps,
        )

    def weight(self, error_mps: float) -> float:
        """The speed weight ``w`` at an airspeed error (reference - airspeed, m/s)."""
        lo, hi, w0 = self.underspeed_start_mps, self.underspeed_full_mps, self.speed_weight
        if error_mps <= lo:
            return w0
        if error_mps >= hi:
            return 2.0
        return w0 + (2.0 - w0) * (error_mps - lo) / (hi - lo)

    def demands(
        self, gamma_c: float, v_dot: float, error_mps: float, down: float, up: float,
        descent: float, climb: float,
    ) -> tuple[float, float]:  # fmt: skip
        """The flight path the loop tends to and the acceleration it demands, from the
        gamma command, the speed loop's acceleration, the command clip ``(down, up)`` and
        the sustained ``(descent, climb)`` (module docstring)."""
        w = self.weight(error_mps)
        a_max = self.max_acceleration_mps2
        sin_c = math.sin(gamma_c)
        room_up = (2.0 - w) * G0_MPS2 * max(math.sin(up) - sin_c, 0.0) + (w - 1.0) * a_max
        room_down = (2.0 - w) * G0_MPS2 * max(math.sin(down) + sin_c, 0.0) + (w - 1.0) * a_max
        v_dot = max(-min(room_down, a_max), min(min(room_up, a_max), v_dot))
        demand = sin_c + v_dot / G0_MPS2
        lack = demand - max(-math.sin(descent), min(math.sin(climb), demand))
        if not lack:
            return gamma_c, v_dot
        return math.asin(max(-1.0, min(1.0, sin_c - 0.5 * w * lack))), v_dot


def reduced_limits(
    profile: AircraftProfile, autopilot: str, params: ReducedParams
) -> ReducedLimits:
    """The limits of ``profile`` flown by ``autopilot``: the command clip of
    :func:`fdm_bridge.setup.climb_limits_of`, the identified energy model, the envelope's
    load factor and angle of attack, the energy split of TECS."""
    from fdm_bridge.setup import climb_limits_of

    env = profile.envelope
    return ReducedLimits(
        climb_limits_of(profile, autopilot),
        params.energy,
        env.min_load_factor,
        env.max_load_factor,
        env.max_alpha_rad,
        TecsEnergy.of(profile) if autopilot == "tecs" else None,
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
        self.bank_rate = self.roll_accel = 0.0
        self.bank_ref = bank  # the last reference (its rate is fed forward)
        self.gamma_cmd = gamma_air
        self.load_factor = math.cos(gamma_air) / math.cos(bank)  # the start is trimmed
        # the trimmed start's angle of attack and throttle (at the trims' density; each
        # step then at its own altitude's)
        energy, sigma = limits.energy, limits.energy.density_ratio_ref
        q = energy.dynamic_pressure(airspeed, sigma)
        self.alpha = energy.alpha(self.load_factor, q)
        level = energy.drag(self.load_factor, q) + energy.mass_kg * G0_MPS2 * math.sin(gamma_air)
        self.throttle = energy.throttle(level, airspeed, sigma)
        self.saturated = False
        # the trimmed start's sideslip has settled, its turn compensation washed out
        self.slip = math.tan(bank)
        self.excess_held = params.turn_excess * (1.0 / max(math.cos(bank), MIN_COS_BANK) - 1.0)

    def advance(
        self, ref: Reference, h: float, wind: tuple[float, float, float], altitude_m: float
    ) -> None:
        step_response(self, ref.gamma_rad, ref.bank_rad, ref.airspeed_mps, h, altitude_m, wind)


def step_response(
    v: ReducedVehicle,
    gamma_ref: float,
    bank_ref: float,
    airspeed_ref: float,
    h: float,
    altitude_m: float,
    wind=(0.0, 0.0, 0.0),
) -> None:
    """Advance ``v`` over ``h`` s holding the references (:data:`SUBSTEPS` semi-implicit Euler
    steps of the module docstring's equations).

    The substeps run on local floats, the clamps written as comparisons: this runs at every
    guidance sample of a reduced flight and of every identification fit, and attribute
    reads, position-list rebuilds and builtin ``min`` / ``max`` calls were most of its cost
    (7000 calls: 0.19 s of CPU -> 0.15 s; a flight of paper.toml made 530k builtin ``min``
    / ``max`` calls, now 220k). The same arithmetic in the same order as the form with the
    builtins: the rewrite was bit-identical."""
    p, lim = v.params, v.limits
    energy = lim.energy
    dt = h / SUBSTEPS
    p_max = p.roll_rate_max_rps
    w2, damp = p.bank_omega_rps**2, 2.0 * p.bank_zeta * p.bank_omega_rps
    lead = p.bank_lead * (bank_ref - v.bank_ref) / h
    lead = _clip(lead, -p_max, p_max)
    v.bank_ref = bank_ref
    sigma = density_ratio(altitude_m)
    # the climb limits once per call, at its start (the TECS loop looks them up at 5 Hz)
    cas = v.airspeed * math.sqrt(sigma)
    down, up = lim.command(cas, v.bank, altitude_m)
    wanted = _clip(gamma_ref, -down, up)
    slew = p.gamma_rate_max_rps * dt
    if lim.tecs is not None:
        load = lim.tecs.gamma_slew_load_factor
        slew = min(slew, G0_MPS2 * load / max(v.airspeed, 1.0) * dt)
    # the command over this call: slewed, and the inner loop's demands at its end
    v.gamma_cmd += _clip(wanted - v.gamma_cmd, -slew * SUBSTEPS, slew * SUBSTEPS)
    v_dot_demand = (airspeed_ref - v.airspeed) / p.airspeed_tau_s
    mass, weight = energy.mass_kg, energy.mass_kg * G0_MPS2
    # what depends on the airspeed alone, once per call (it changes little within one)
    q = energy.dynamic_pressure(max(v.airspeed, 1.0), sigma)
    idle, full = energy.thrust_range(max(v.airspeed, 1.0), sigma)
    target = v.gamma_cmd
    lowest, highest = -math.inf, math.inf  # the total energy rate the loop asks for, sin(gamma)
    if lim.tecs is not None:
        # TECS clips its energy demand to what it believes is sustained (the command clip),
        # whatever the throttle could still give
        descent, climb = climb_angles(energy.drag(v.load_factor, q), idle, full, weight)
        descent, climb = min(descent, down), min(climb, up)
        error = airspeed_ref - v.airspeed
        target, v_dot_demand = lim.tecs.demands(
            v.gamma_cmd, v_dot_demand, error, down, up, descent, climb
        )
        lowest, highest = -math.sin(descent), math.sin(climb)
    top = min(lim.load_max, energy.stall_load(q, lim.alpha_max_rad))
    n_min = lim.load_min
    # the drag polar at this dynamic pressure: D = d0 + d2 n^2
    qs = q * energy.wing_area_m2
    d0, d2 = qs * energy.cd0, energy.k_induced * weight * weight / qs
    push = mass * v_dot_demand
    gain = G0_MPS2 * p.gamma_tau_s
    lag = min(1.0, dt / p.load_tau_s)
    eta, entry = p.turn_efficiency, p.turn_entry_s
    roll_lag = min(1.0, dt / p.roll_lag_s) if p.roll_lag_s > 0.0 else 1.0
    slip_lag = min(1.0, dt / p.slip_lag_s) if p.slip_lag_s > 0.0 else 0.0  # 0: unlagged tilt
    excess, washout = p.turn_excess, min(1.0, dt / p.excess_washout_s)
    slip, held = v.slip, v.excess_held
    bank, bank_rate, gamma, speed, n = v.bank, v.bank_rate, v.gamma_air, v.airspeed, v.load_factor
    roll_accel = v.roll_accel
    heading, (north, east, down_m) = v.heading, v.p_ned_m
    w_n, w_e, w_d = wind
    cos, sin, atan2 = math.cos, math.sin, math.atan2
    saturated = False
    for _ in range(SUBSTEPS):
        demand = w2 * (bank_ref - bank) + damp * (lead - bank_rate)
        roll_accel += (demand - roll_accel) * roll_lag
        rate = bank_rate + roll_accel * dt
        rate = p_max if rate > p_max else rate
        bank_rate = -p_max if rate < -p_max else rate
        bank += bank_rate * dt
        airspeed = speed if speed >= 1.0 else 1.0
        # the lift's tilt mu: tan(mu) = tan(phi) - (1 - eta) s, s building towards tan(phi)
        # over tau_beta (a slipping turn tilts it less once its sideslip has built up)
        sin_bank, cos_bank = sin(bank), cos(bank)
        if slip_lag:
            tan_bank = sin_bank / cos_bank
            if abs(tan_bank) < abs(slip):
                slip = tan_bank  # a falling bank takes its sideslip with it
            else:
                slip += (tan_bank - slip) * slip_lag
            mu = atan2(sin_bank - (1.0 - eta) * slip * cos_bank, cos_bank)
        else:
            mu = atan2(eta * sin_bank, cos_bank)
        cos_gamma, cos_mu, sin_mu = cos(gamma), cos(mu), sin(mu)
        sag = entry * abs(bank_rate)
        wanted_load = (cos_gamma + airspeed * (target - sag - gamma) / gain) / (
            cos_mu if cos_mu >= MIN_COS_BANK else MIN_COS_BANK
        )
        if excess:
            # the loop's compensation for the bank beyond the turn's load, washed out
            ff = excess * (1.0 / (cos_bank if cos_bank >= MIN_COS_BANK else MIN_COS_BANK) - 1.0)
            held += (ff - held) * washout
            wanted_load += ff - held
        n += (wanted_load - n) * lag
        n = top if n > top else n  # the lift can give no more
        n = n_min if n < n_min else n
        psi_dot = G0_MPS2 * n * sin_mu / (airspeed * cos_gamma)
        gamma += G0_MPS2 * (n * cos_mu - cos_gamma) / airspeed * dt
        # the energy equation: the thrust the demand needs, within the throttle's stops
        drag = d0 + d2 * n * n
        gravity = weight * sin(gamma)
        most = drag + weight * highest
        most = full if most > full else most
        least = drag + weight * lowest
        least = idle if least < idle else least
        least = most if least > most else least
        thrust = drag + gravity + push
        if thrust > most or thrust < least:
            saturated = True
            thrust = most if thrust > most else least
        speed += (thrust - drag - gravity) / mass * dt
        v_h = speed * cos(gamma)
        heading += psi_dot * dt
        north += (v_h * cos(heading) + w_n) * dt
        east += (v_h * sin(heading) + w_e) * dt
        down_m += (-speed * sin(gamma) + w_d) * dt
    v.bank, v.bank_rate, v.gamma_air, v.airspeed, v.load_factor = bank, bank_rate, gamma, speed, n
    v.roll_accel = roll_accel
    v.slip, v.excess_held = slip, held
    v.heading, v.p_ned_m = heading, [north, east, down_m]
    v.alpha = energy.alpha(n, q)
    v.throttle = energy.throttle(thrust, airspeed, sigma)
    v.saturated = saturated


def _clip(x: float, lo: float, hi: float) -> float:
    """``max(lo, min(hi, x))`` on floats (the clamps of the substeps, written out alike)."""
    x = hi if x > hi else x
    return lo if x < lo else x


def simulate_response(
    params: ReducedParams,
    limits: ReducedLimits,
    t: np.ndarray,
    reference: np.ndarray,
    start: tuple[float, float, float],
    altitude_m: float,
) -> np.ndarray:
    """The model's (N, 4) [bank, gamma, airspeed, course change] at the samples ``t`` of a
    manoeuvre whose (N, >=3) references [gamma, bank, airspeed] are held from each sample to
    the next, starting at ``start`` = (bank, gamma, airspeed) (what identification fits)."""
    bank, gamma, airspeed = start
    v = ReducedVehicle(params, limits, [0.0, 0.0, 0.0], 0.0, gamma, airspeed, bank)
    out = np.empty((len(t), 4))
    for i in range(len(t)):
        out[i] = v.bank, v.gamma_air, v.airspeed, v.heading
        if i + 1 < len(t):
            step_response(
                v,
                reference[i, 0],
                reference[i, 1],
                reference[i, 2],
                t[i + 1] - t[i],
                altitude_m,
            )
    return out


def fly_reduced(setup: Setup, law: Law, params: ReducedParams, autopilot: str) -> FlightResult:
    """Fly the case ``setup`` on the reduced rung of its aircraft with the parameters
    identified for ``autopilot``."""
    limits = reduced_limits(setup.profile, autopilot, params)
    vehicle = ReducedVehicle(params, limits, **start_state(setup))
    return fly_point_mass(setup, vehicle, "reduced", law)
