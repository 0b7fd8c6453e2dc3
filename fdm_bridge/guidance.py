r"""The guidance adapter: a kinematic law's command translated into references a fixed-wing
aircraft can fly. Plain floats, no JSBSim: the ladder's point-mass rungs and the JSBSim
flight share it (:mod:`dnfsim.ladder`).

A law (:mod:`nav.law`) is evaluated on the vehicle's state in workspace units,
``n = [p_ned_m / metres_per_unit, bank, gamma, course]``: position, bank, and the direction
of the velocity over ground (flight-path angle and course). Each translation is explicit and
flagged per sample (the ``Reference`` flags):

* **speed** — ``airspeed = clip(u * metres_per_unit, v_floor, v_cruise)`` in calibrated
  airspeed, flown as true airspeed (times the current TAS / CAS), slewed at
  ``airspeed_rate`` (``speed_clipped`` when the clip binds). ``v_floor = speed_margin *
  min_airspeed / sqrt(cos(max_bank))`` is the lowest level speed scaled to the largest bank
  (stall speed grows with sqrt(n), n = 1 / cos(bank)), plus a margin. The speed stays an
  airspeed in wind.
* **reversing** — u < 0 cannot be flown: the aircraft flies forward at ``v_floor`` and
  keeps turning to the law's heading (``reversing``). Where the law steers the nose against
  the motion it wants (``Command.backwards``: the paper's law for ``x > 0`` points the nose
  along +grad V and backs up), the aircraft flies the motion: course ``phi3_d + pi`` and
  flight-path angle ``-phi2_d`` (``front_side``).
* **turn rate** — ``chi_dot = ff + K wrap(chi_d - chi)``, capped (``rate_capped``):

  - ``lateral = "latched"`` (default): the gain ``K = cap / proportional_region`` makes the
    demand proportional within ``proportional_region`` (30 deg) of the course and saturated
    beyond it; ``ff`` is the feed-forward of the demanded course's own rate (its change over
    the last guidance period, dropped when it jumps by more than the cap could follow); near
    +-180 deg of error the turn direction is latched (hysteresis ``latch_band``), so that
    the demand does not flip sides when the error crosses 180 deg (the figure-eights);
  - ``lateral = "plain"``: ``K = k_phi3`` of the law, no feed-forward, no latch (the adapter
    before the autopilot review, kept for A/B comparisons).

  The cap is the air-relative turn: a heading rate ``psi_dot <= eta g tan(phi_max) / V_a``
  (and ``max_turn_rate``), i.e. ``chi_dot <= eta g tan(phi_max) cos(gamma) cos(chi - psi) /
  V_gh`` over ground (``V_gh``: horizontal ground speed, ``psi``: heading; ``eta``: the
  profile's measured turn efficiency, the heading rate of a steady turn over ``g tan(phi) /
  V_a``, 1 for a coordinated turn, below 1 for an aircraft that slips in its turns).
* **flight-path angle** — ``gamma_d`` clipped to the sustained climb and descent at the
  current airspeed, bank and altitude (``gamma_clipped``): the profile's measured climb table
  where it has one (looked up every ``CLIMB_LIMITS_PERIOD_S``, as the TECS loop looks up its
  own), else its constant envelope limits. The autopilot protects the speed.
* **bank** — ``coordinated``: the bank of a steady turn at the demanded course rate, in
  the air: ``tan(phi) = V_a psi_dot / (eta g)`` with ``psi_dot = V_gh chi_dot / (V_a
  cos(gamma) cos(chi - psi))``, i.e. ``tan(phi) = V_gh chi_dot / (eta g cos(gamma) cos(chi -
  psi))`` (in still air, coordinated, ``tan(phi) = V chi_dot / g``); ``paper``: phi1_d of
  eq. (4b), clipped to ``+-phi_max`` (it banks a fixed-wing away from its turn). Both fly the
  bank directly.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

from nav import Command

G0_MPS2 = 9.80665
TAU = math.tau
MIN_AIRSPEED_FOR_RATES_MPS = 1.0  # turn-rate cap and bank use max(V, this): no V = 0 poles
MIN_COS = 0.2  # cos(chi - psi) and cos(gamma) floors in the air-relative turn
CLIMB_LIMITS_PERIOD_S = 0.2  # the climb table is looked up at 5 Hz (3.6 us a lookup)

ClimbLimits = Callable[[float, float, float], tuple[float, float]]
"""``(calibrated airspeed m/s, bank rad, altitude m) -> (max descent, max climb)``, rad,
both positive."""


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
    turn_efficiency: float = 1.0  # eta: the heading rate is eta g tan(bank) / V_a

    @cached_property
    def floor_airspeed_mps(self) -> float:
        """v_floor: ``speed_margin`` times the level stall speed at the largest bank."""
        return self.speed_margin * self.min_airspeed_mps / math.sqrt(math.cos(self.max_bank_rad))

    @cached_property
    def g_tan_max_bank(self) -> float:
        """eta g tan(max bank): the turn-rate cap times the airspeed, m/s^2."""
        return self.turn_efficiency * G0_MPS2 * math.tan(self.max_bank_rad)


class AirState(NamedTuple):
    """What the adapter reads of the vehicle (besides the law's command), SI and rad."""

    course_rad: float  # over ground
    heading_rad: float  # where the nose points (the course in still air)
    gamma_rad: float  # flight-path angle over ground
    bank_rad: float
    airspeed_mps: float  # true airspeed
    tas_per_cas: float  # true over calibrated airspeed (the air-density correction)
    ground_speed_mps: float  # horizontal
    altitude_m: float  # above sea level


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
    """What the adapter needs besides the command.

    Parameters
    ----------
    limits : the envelope.
    metres_per_unit : the workspace scale.
    k_phi3 : the law's azimuth gain (1/s), the gain of ``lateral = "plain"``.
    dt_s : the guidance period.
    bank_mode : ``coordinated`` or ``paper``.
    lateral : ``latched`` or ``plain`` (see the module docstring).
    climb_limits : the sustained flight-path range at (CAS, bank, altitude); ``None``: the
        envelope's constants.
    proportional_region_rad : course error where the latched demand reaches the cap.
    latch_band_rad : hysteresis of the turn-direction latch near 180 deg of error.
    """

    limits: GuidanceLimits
    metres_per_unit: float
    k_phi3: float
    dt_s: float
    bank_mode: str = "coordinated"
    lateral: str = "latched"
    climb_limits: ClimbLimits | None = None
    proportional_region_rad: float = math.radians(30.0)
    latch_band_rad: float = math.radians(30.0)


class Guidance:
    """The adapter of one flight (stateful: the airspeed reference's slew, the turn-direction
    latch and the last demanded course).

    ``Guidance(settings)(cmd, air) -> Reference`` at every guidance sample;
    :meth:`translate` is the same on plain floats (the JSBSim flight's hot path).
    """

    def __init__(self, settings: GuidanceSettings, airspeed_ref_mps: float | None = None):
        self.settings = settings
        lim = settings.limits
        self._v_floor = lim.floor_airspeed_mps
        self._airspeed_ref = airspeed_ref_mps
        self._step = lim.airspeed_rate_mps2 * settings.dt_s
        self._latched = settings.lateral == "latched"
        self._direction = 0.0  # the latched turn direction, +-1 (0: none yet)
        self._chi_d_prev: float | None = None
        # the climb limits, looked up every CLIMB_LIMITS_PERIOD_S (as the TECS loop does)
        self._climb_every = max(1, round(CLIMB_LIMITS_PERIOD_S / settings.dt_s))
        self._climb_age = self._climb_every
        self._climb = (lim.max_descent_gamma_rad, lim.max_climb_gamma_rad)
        # the settings as plain floats for translate(), the hot path (no attribute chains)
        self._mpu, self._cruise = settings.metres_per_unit, lim.cruise_airspeed_mps
        self._g_tan, self._max_rate = lim.g_tan_max_bank, lim.max_turn_rate_rps
        self._g_turn = lim.turn_efficiency * G0_MPS2
        self._max_bank, self._k_phi3 = lim.max_bank_rad, settings.k_phi3
        self._coordinated = settings.bank_mode == "coordinated"
        self._climb_limits = settings.climb_limits
        self._dt, self._region = settings.dt_s, settings.proportional_region_rad
        self._latch_from = math.pi - settings.latch_band_rad

    def __call__(self, cmd: Command, air: AirState) -> Reference:
        """The references for one command (see the module docstring)."""
        return Reference._make(self.translate(cmd, *air))

    def translate(self, cmd: Command, course_rad: float, heading_rad: float, gamma_rad: float,
                  bank_rad: float, airspeed_mps: float, tas_per_cas: float,
                  ground_speed_mps: float, altitude_m: float) -> tuple:  # fmt: skip
        """:meth:`__call__` on the :class:`AirState` fields, returning the
        :class:`Reference` fields as a plain tuple. Every ``clamp``, ``min`` and ``max`` is
        written out as comparisons (the same operands in the same order, so the same
        floats). With the settings hoisted and no tuples of the air state or the references
        it costs 6.2-10.5 us a call in ``bench_closed_loop.py``'s breakdown where the
        ``AirState`` and ``__call__`` cost 13.5-20.2 us (c172p, load 8)."""
        front_side = cmd.backwards > 0.0
        chi_d = cmd.phi3_d + math.pi if front_side else cmd.phi3_d
        gamma_d = -cmd.phi2_d if front_side else cmd.phi2_d
        # speed (calibrated), then true airspeed, slewed
        reversing = cmd.u < 0.0
        v_floor, cruise = self._v_floor, self._cruise
        demand = v_floor if reversing else cmd.u * self._mpu / tas_per_cas
        target = v_floor if v_floor > demand else demand
        target = cruise if cruise < target else target
        speed_clipped = not reversing and target != demand
        target *= tas_per_cas
        previous = airspeed_mps if self._airspeed_ref is None else self._airspeed_ref
        lo, hi = previous - self._step, previous + self._step
        airspeed = lo if lo > target else target
        airspeed = hi if hi < airspeed else airspeed
        self._airspeed_ref = airspeed
        # flight-path angle
        if self._climb_limits is not None:
            if self._climb_age >= self._climb_every:
                self._climb = self._climb_limits(airspeed_mps / tas_per_cas, bank_rad, altitude_m)
                self._climb_age = 0
            self._climb_age += 1
        descent, climb = self._climb
        gamma = -descent if -descent > gamma_d else gamma_d
        gamma = climb if climb < gamma else gamma
        # turn rate over ground, capped by the air-relative turn
        floor = MIN_AIRSPEED_FOR_RATES_MPS
        v_a = floor if floor > airspeed_mps else airspeed_mps
        v_gh = floor if floor > ground_speed_mps else ground_speed_mps
        cos_crab = math.cos(course_rad - heading_rad)
        cos_crab = MIN_COS if cos_crab < MIN_COS else cos_crab
        cos_gamma = math.cos(gamma_rad)
        cos_gamma = MIN_COS if cos_gamma < MIN_COS else cos_gamma
        air_to_ground = cos_gamma * cos_crab * v_a / v_gh  # chi_dot per psi_dot
        rate_cap = self._g_tan / v_a
        rate_cap = self._max_rate if self._max_rate < rate_cap else rate_cap
        rate_cap *= air_to_ground
        error = math.remainder(chi_d - course_rad, TAU)
        latched = self._latched
        rate = self._latched_rate(chi_d, error, rate_cap) if latched else self._k_phi3 * error
        rate_capped = abs(rate) > rate_cap
        rate = -rate_cap if -rate_cap > rate else rate
        rate = rate_cap if rate_cap < rate else rate
        if self._coordinated:
            bank = math.atan(v_a * (rate / air_to_ground) / self._g_turn)
        else:
            bank = cmd.phi1_d
        max_bank = self._max_bank
        bank = -max_bank if -max_bank > bank else bank
        bank = max_bank if max_bank < bank else bank
        course = math.remainder(chi_d, TAU)  # wrap_angle(chi_d), inline
        return (
            math.pi if course == -math.pi else course, gamma, bank, airspeed, rate,
            speed_clipped, reversing, rate_capped, gamma != gamma_d, front_side,
        )  # fmt: skip

    def _latched_rate(self, chi_d: float, error: float, rate_cap: float) -> float:
        """Feed-forward plus proportional course rate, the turn direction latched near
        180 deg of error."""
        direction = self._direction
        if abs(error) > self._latch_from and error * direction < 0.0:
            error += direction * TAU  # keep turning the way the turn began
        if abs(error) > 1e-9:
            self._direction = math.copysign(1.0, error)
        ff = 0.0
        previous = self._chi_d_prev
        if previous is not None:
            step = math.remainder(chi_d - previous, TAU)
            if abs(step) <= rate_cap * self._dt:  # a jump is not a rate: no feed-forward
                ff = step / self._dt
        self._chi_d_prev = chi_d
        return ff + rate_cap / self._region * error
