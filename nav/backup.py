"""The backups of the safety layer (:mod:`nav.safety`, docs/safety.md) as geometry: a
:class:`Loiter` after its straight lead-in, the smallest loiter radius in a wind, the distance
from a lead-in's segment and the closed-form step bound of one guidance period. Plain floats,
no state."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

from nav.control import clamp
from nav.sensors import PERFECT, ErrorBound

if TYPE_CHECKING:
    from nav.law import VehicleLimits

SQRT2 = math.sqrt(2.0)  # two independent noises of one sigma differ by sqrt(2) sigma
MAX_LEVEL_GAMMA = 1.2  # rad: tan(gamma) is evaluated at most here (a steeper state is bad)


class Loiter(NamedTuple):
    """A loiter circle over ground: centre ``(cx, cy)`` (units), ``radius`` (units),
    ``side`` (+1 right / course increasing, -1 left), the altitude band ``[z_lo, z_hi]``
    (NED down, units: ``z_hi`` is its lowest altitude) it occupies, ``z_hold``, the
    altitude it levels off at, ``drift``, how far (units) the circle's centre may move
    while the vehicle rolls into it (the turn lag), and the straight lead-in flown first:
    ``lead`` units along ``course`` (rad) from the state's position to the circle's tangent
    point (0: the circle starts at the state, tangent to its course)."""

    cx: float
    cy: float
    radius: float
    side: float
    z_lo: float
    z_hi: float
    z_hold: float
    drift: float = 0.0
    lead: float = 0.0
    course: float = 0.0

    def lead_in(self) -> tuple[float, float, float, float]:
        """The straight lead-in flown before the circle, ``(x0, y0, x1, y1)`` (units): from
        the state's position along ``course`` for ``lead``, to the circle's tangent point
        (a point where ``lead`` is 0)."""
        c, s = math.cos(self.course), math.sin(self.course)
        x1, y1 = self.cx + self.side * self.radius * s, self.cy - self.side * self.radius * c
        return x1 - self.lead * c, y1 - self.lead * s, x1, y1


def loiter_radius(min_turn_radius: float, speed: float, wind_speed: float, factor: float) -> float:
    """The smallest circle over ground flown within ``omega_max / factor`` at airspeed
    ``speed`` in a horizontal wind of ``wind_speed`` (units/s): ``factor min_turn_radius
    (1 + w/V)^2``, ``min_turn_radius = speed / omega_max`` (:mod:`nav.safety`)."""
    ratio = wind_speed / speed
    if not 0.0 <= ratio < 1.0:
        raise ValueError(f"wind {wind_speed:g} units/s: must be below the airspeed {speed:g}")
    return factor * min_turn_radius * (1.0 + ratio) ** 2


def segment_distance(px: float, py: float, x0: float, y0: float, x1: float, y1: float) -> float:
    """The distance of the point ``(px, py)`` from the segment ``(x0, y0)-(x1, y1)``."""
    sx, sy = x1 - x0, y1 - y0
    l2 = sx * sx + sy * sy
    t = 0.0 if l2 == 0.0 else clamp(((px - x0) * sx + (py - y0) * sy) / l2, 0.0, 1.0)
    return math.hypot(px - x0 - t * sx, py - y0 - t * sy)


def step_bound(vehicle: VehicleLimits, radius: float, airspeed_max: float, wind: float,
               period: float, level_gain: float,
               sensing: ErrorBound = PERFECT) -> float:  # fmt: skip
    """A bound (units) on how much of a backup's clearance from the state
    :meth:`nav.safety.BackupFilter.predict` predicts the state one ``period`` later can
    have lost (``radius``: the backup's lever arm, its circle centre's distance from the
    state), for *any* motion within the envelope model's clips
    (docs/safety.md, "Proposition", A6): true airspeed in ``[floor_speed, airspeed_max]``,
    a heading rate through the air at most ``max_turn_rate cruise_speed / floor_speed`` (the
    bank's cap at the floor speed), a course rate over ground at most that times ``V / (V -
    w)``, the flight-path angle anywhere within the climb limits. The terms of
    :func:`nav.safe_law.one_step_loss`: both displacements are shorter than ``V_g,max h``
    (``2 V_g,max h``); both course changes are within their caps (``R (omega_hi +
    omega_cap) h``, the prediction's cap ``max_turn_rate`` taken over ground in wind, a
    conservative rounding); both
    flight-path angles are within the limits (``V_g,max (tan climb + tan descent) /
    level_gain``); no drift term (0 without a turn lag, the envelope model's case). With
    sensing errors (``sensing``, :func:`nav.sensors.error_bound`) both states are sensed,
    each with its own noise: their difference, ``sqrt(2) (e_p + radius e_chi)`` at the same
    sigmas, and ``V_g,max hold`` for the jump of a held position fix (a bias and a constant
    latency move both states alike: nothing here; the inflation covers them,
    :class:`nav.safety.BackupFilter`)."""
    v_lo = min(vehicle.floor_speed, vehicle.cruise_speed)
    v_g = airspeed_max + wind
    to_ground = v_lo / (v_lo - wind) if wind < v_lo else math.inf
    omega_hi = vehicle.max_turn_rate * vehicle.cruise_speed / v_lo * to_ground
    omega_cap = vehicle.max_turn_rate * airspeed_max / max(airspeed_max - wind, 1e-9)
    g = MAX_LEVEL_GAMMA
    tans = math.tan(min(vehicle.max_climb, g)) + math.tan(min(vehicle.max_descent, g))
    noise = SQRT2 * (sensing.position_noise + radius * sensing.course_noise) + v_g * sensing.hold_s
    return period * (2.0 * v_g + radius * (omega_hi + omega_cap)) + v_g * tans / level_gain + noise
