r"""The guidance adapter: the kinematic law's command translated into references an aircraft
can fly. Pure functions on floats; no JSBSim here.

The law (:class:`nav.Controller`) is evaluated on the aircraft's own state in workspace
units: ``n = [p_ned_m / metres_per_unit, bank, flight-path angle gamma, course chi]``
(the aircraft's orientation for the law is its velocity direction and its bank).
Each translation is explicit, switchable where a choice exists, and flagged per sample:

* **speed** — ``airspeed = clip(u * metres_per_unit, v_floor, v_cruise)``, slewed at
  ``airspeed_rate`` (``speed_clipped`` when the clip binds). The law asks for up to
  ``u_max * metres_per_unit`` (720 m/s for the c172p) far from the target and for nothing
  at it: the aircraft cruises, and slows down to ``v_floor`` near the target.
  ``v_floor = speed_margin * min_airspeed / sqrt(cos(max_bank))`` is the lowest level
  speed scaled to the largest bank (stall speed grows with sqrt(n), n = 1 / cos(bank)),
  plus a margin. Envelope speeds are calibrated airspeeds (stall is): the true airspeed
  reference is the calibrated one times the current TAS / CAS ratio.
* **reversing** — u < 0 cannot be flown. The aircraft keeps flying forward at ``v_floor``
  (the tightest turn it has) and keeps turning to the law's heading (``reversing``).
  Where ``x > 0`` the law points the nose along +grad V and backs up; the aircraft flies
  the direction the law moves the vehicle instead, -grad V: course ``phi3_d + pi`` and
  flight-path angle ``-phi2_d`` (``front_side``).
* **turn rate** — ``chi_dot = k_phi3 wrap(chi_d - chi)`` capped at
  ``min(g tan(phi_max) / V, max_turn_rate)`` (``rate_capped``).
* **flight-path angle** — ``gamma_d`` clipped to the sustained climb/descent range
  (``gamma_clipped``). Speed before climb (a slow climbing turn stalls the aircraft): with
  ``e = (V - v_floor) / (v_floor - min_airspeed)`` the climb limit falls linearly from the
  sustained climb at ``e = 0.3`` to the sustained descent at ``e = -0.7``.
* **bank** — ``coordinated``: :math:`\tan\phi = V \dot\chi \cos\gamma / g`, the bank a real
  turn needs; ``paper``: phi1_d of eq. (4b) clipped to ``+-phi_max`` (NOTES.md: it spirals a
  c172p into the ground). Both fly the bank directly (the inner loop's course term off).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

from nav import Command, wrap_angle
from nav.control import clamp

G0_MPS2 = 9.80665
TAU = math.tau
_new = tuple.__new__
# speed before climb: the climb limit ramps from the sustained descent at e = -0.7 to the
# sustained climb at e = 0.3, e = (calibrated airspeed - v_floor) / (v_floor - v_min)
CLIMB_RAMP = (-0.7, 0.3)
MIN_AIRSPEED_FOR_RATES_MPS = 1.0  # turn-rate cap and bank use max(V, this): no V = 0 poles


@dataclass(frozen=True)
class GuidanceLimits:
    """Envelope numbers the adapter clips to (SI, rad)."""

    min_airspeed_mps: float
    max_airspeed_mps: float
    max_bank_rad: float
    max_climb_gamma_rad: float
    max_descent_gamma_rad: float
    max_turn_rate_rps: float
    cruise_airspeed_mps: float
    airspeed_rate_mps2: float
    speed_margin: float = 1.2

    @cached_property
    def floor_airspeed_mps(self) -> float:
        """v_floor: ``speed_margin`` times the level stall speed at the largest bank."""
        return self.speed_margin * self.min_airspeed_mps / math.sqrt(math.cos(self.max_bank_rad))

    @cached_property
    def g_tan_max_bank(self) -> float:
        """g tan(max bank): the turn-rate cap times the airspeed, m/s^2."""
        return G0_MPS2 * math.tan(self.max_bank_rad)


class Reference(NamedTuple):
    """References for the inner loop and the flags of the translations that were active."""

    course_rad: float
    gamma_rad: float
    bank_rad: float
    airspeed_mps: float
    turn_rate_rps: float
    speed_clipped: bool
    reversing: bool
    rate_capped: bool
    gamma_clipped: bool
    front_side: bool


FLAGS = Reference._fields[5:]  # the translation flags, in Reference order


@dataclass(frozen=True)
class GuidanceSettings:
    """What the adapter needs besides the command: limits, scale, the law's azimuth gain
    k_phi3 (1/s), the guidance period (s) and the bank translation."""

    limits: GuidanceLimits
    metres_per_unit: float
    k_phi3: float
    dt_s: float
    bank_mode: str = "coordinated"

    @cached_property
    def constants(self) -> tuple:
        """What :func:`translate` reads, unpacked once per call (cheaper than attributes)."""
        lim = self.limits
        return (
            lim.floor_airspeed_mps,
            lim.min_airspeed_mps,
            lim.cruise_airspeed_mps,
            lim.airspeed_rate_mps2 * self.dt_s,
            lim.max_climb_gamma_rad,
            lim.max_descent_gamma_rad,
            lim.g_tan_max_bank,
            lim.max_turn_rate_rps,
            lim.max_bank_rad,
            self.metres_per_unit,
            self.k_phi3,
            self.bank_mode == "coordinated",
        )


def translate(
    cmd: Command,
    course_rad: float,
    airspeed_mps: float,
    tas_per_cas: float,
    airspeed_ref_mps: float,
    settings: GuidanceSettings,
) -> Reference:
    """Turn one law command into inner-loop references (see the module docstring).

    Parameters
    ----------
    cmd : the law on the aircraft's state.
    course_rad, airspeed_mps : the aircraft's course and true airspeed now.
    tas_per_cas : true over calibrated airspeed now (the air-density correction).
    airspeed_ref_mps : the true-airspeed reference written at the previous step.
    settings : the run's constants.
    """
    (v_floor, v_min, v_cruise, step, max_climb, max_descent, g_tan_max_bank, max_rate,
     max_bank, mpu, k_phi3, coordinated) = settings.constants  # fmt: skip
    front_side = cmd.backwards > 0.0
    chi_d = cmd.phi3_d + math.pi if front_side else cmd.phi3_d
    gamma_d = -cmd.phi2_d if front_side else cmd.phi2_d
    reversing = cmd.u < 0.0
    demand = v_floor if reversing else cmd.u * mpu / tas_per_cas  # calibrated
    target = clamp(demand, v_floor, v_cruise)
    speed_clipped = not reversing and target != demand
    target *= tas_per_cas
    airspeed = clamp(target, airspeed_ref_mps - step, airspeed_ref_mps + step)
    calibrated = airspeed_mps / tas_per_cas
    energy = (calibrated - v_floor) / (v_floor - v_min)
    lo, hi = CLIMB_RAMP
    w = clamp((energy - lo) / (hi - lo), 0.0, 1.0)
    climb = w * max_climb - (1.0 - w) * max_descent
    gamma = clamp(gamma_d, -max_descent, climb)
    v = max(airspeed_mps, MIN_AIRSPEED_FOR_RATES_MPS)
    rate_cap = min(g_tan_max_bank / v, max_rate)
    rate = k_phi3 * math.remainder(chi_d - course_rad, TAU)  # k_phi3 wrap(chi_d - chi)
    rate_capped = abs(rate) > rate_cap
    rate = clamp(rate, -rate_cap, rate_cap)
    bank = math.atan(v * rate * math.cos(gamma) / G0_MPS2) if coordinated else cmd.phi1_d
    bank = clamp(bank, -max_bank, max_bank)
    # tuple.__new__, positional: this runs at every guidance step
    return _new(Reference, (wrap_angle(chi_d), gamma, bank, airspeed, rate, speed_clipped,
                            reversing, rate_capped, gamma != gamma_d, front_side))  # fmt: skip
