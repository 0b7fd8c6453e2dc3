r"""The path followers: ``l1`` (Park, Deyst & How 2004) and ``vector-field`` (Nelson,
Barber, McLain & Beard 2007), on a :class:`nav.peers.path.Path` (docs/peers.md).

**L1 nonlinear guidance.** A reference point on the path ``L1`` ahead of the vehicle (the
first path point at horizontal distance ``L1``), ``eta`` the angle from the velocity to the
line of sight to it, and the lateral acceleration

.. math:: a = 2 V^2 \sin\eta / L_1 ,

i.e. the course rate ``chi_dot = a / V = 2 V sin(eta) / L1`` (capped), which the kinematic
model integrates (``omega3``). On a circle of radius R flown on the path, ``sin(eta) = L1 /
(2 R)`` (the chord's angle to the tangent) and ``a = V^2 / R``. The aircraft's guidance
adapter flies a course, not a rate: its demand ``ff + K wrap(chi_d - chi)`` with ``chi_d =
lambda - eta_p`` (``lambda``: the line-of-sight bearing, ``eta_p``: the angle between the
path's tangent at the nearest point and the chord from it to the reference point) has the
same equilibria as L1 on lines and circles (course on the tangent, ``eta = eta_p``) and is
L1's law linearised with ``L1 = 2 V / K``, the default.

**Vector field.** On a line of course ``chi_q`` with signed cross-track error ``e`` (right
positive) ``chi_d = chi_q - chi_inf (2/pi) atan(k_line e)``; on an orbit of centre c,
radius rho and direction lambda (+1 clockwise from above) ``chi_d = gamma + lambda (pi/2 +
atan(k_orbit (d - rho) / rho))``, ``d`` and ``gamma`` the distance and bearing from c. The
course rate is the field's own rate along the motion plus ``K wrap(chi_d - chi)``, capped
(the paper's sliding-mode term ``kappa sat(chi_tilde / epsilon)`` with ``epsilon`` the
proportional region).

**Vertical (both).** The flight-path angle towards the path's altitude a lookahead ahead,
within the climb and descent limits.

**Path.** ``path=`` (the planner's, :mod:`nav.peers.planned`), else
:func:`default_path`. Progress along the path is monotone: the nearest point is searched
from the last one up to a window ahead (the law is stateful: one law per run, as
:func:`nav.law.make_law` makes them).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from nav.control import Command, clamp, wrap_angle
from nav.peers.common import (
    Finisher,
    Flight,
    altitude_gamma,
    course_rate,
    flight_of,
    gamma_rate,
)
from nav.peers.path import Path, approach_path

if TYPE_CHECKING:
    from nav.law import VehicleLimits
    from nav.scenario import Scenario

PATH_TURN_RADII = 1.2
"""The default path's turns, in minimum turn radii (a margin for the follower)."""
GATE_TURN_RADII = 2.0
"""The default path's gate on the approach line, in path turn radii behind the target."""
EXTENSION_TURN_RADII = 3.0
"""The approach line goes on past the target this far (path turn radii), then the loiter."""
GRADE_SHARE = 0.8
"""The default path climbs (descends) at this share of the vehicle's limit."""
WINDOW_TURN_RADII = 2.5
"""Nearest-point search window ahead of the last progress, minimum turn radii (less than a
helix loop, 2 pi radii, so that the loop above is not taken for the one flown)."""


def l1_acceleration(speed: float, l1_distance: float, eta: float) -> float:
    """Park, Deyst & How's lateral acceleration ``2 V^2 sin(eta) / L1`` (units/s^2)."""
    return 2.0 * speed * speed * math.sin(eta) / l1_distance


def default_l1(fl: Flight) -> float:
    """``L1 = 2 V / K``: the L1 distance whose linearised law has the adapter's gain K (about
    1.05 minimum turn radii)."""
    return 2.0 * fl.speed / fl.k_rate


def default_path(scenario: Scenario, fl: Flight) -> Path:
    """The path without a planner: the Dubins CSC turn-in from the start pose to the gate,
    the approach line through the target and past it (:func:`nav.peers.path.approach_path`)."""
    radius = PATH_TURN_RADII * fl.turn_radius
    grades = (math.tan(GRADE_SHARE * fl.max_climb), math.tan(GRADE_SHARE * fl.max_descent))
    return approach_path(scenario.start_ned, scenario.start_attitude[2], scenario.target_ned,
                         scenario.target_azimuth, radius, GATE_TURN_RADII * radius,
                         EXTENSION_TURN_RADII * radius, grades, scenario.workspace)  # fmt: skip


@dataclass(eq=False)
class _Follower:
    """Progress along the path (monotone within the search window)."""

    path: Path
    fl: Flight
    finisher: Finisher

    def __post_init__(self) -> None:
        self.window = WINDOW_TURN_RADII * self.fl.turn_radius
        self._s = 0.0

    def progress(self, q: Sequence[float]) -> float:
        """The arc length of the path's point nearest to ``q``, from the last one on."""
        self._s = self.path.nearest(q, self._s, self._s + self.window)
        return self._s


@dataclass(eq=False)
class L1Law(_Follower):
    """``l1``: see the module docstring."""

    l1_distance: float

    def __call__(self, n: Sequence[float]) -> Command:
        x, y, z, _, gamma, chi = n
        path, fl, l1 = self.path, self.fl, self.l1_distance
        s = self.progress(n)
        s_ref = path.lookahead(n, s, l1)
        rx, ry, rz = path.point(s_ref)
        los = math.atan2(ry - y, rx - x)
        eta = wrap_angle(los - chi)
        # beyond 90 deg sin(eta) would fall back towards 0: hold the largest demand
        eta_held = math.copysign(math.pi / 2, eta) if abs(eta) > math.pi / 2 else eta
        omega3 = l1_acceleration(fl.speed, l1, eta_held) / fl.speed
        omega3 = clamp(omega3, -fl.max_turn_rate, fl.max_turn_rate)
        px, py, _ = path.point(s)
        eta_p = 0.0
        if math.hypot(rx - px, ry - py) > 1e-9:
            eta_p = wrap_angle(math.atan2(ry - py, rx - px) - path.course(s))
        gamma_d = altitude_gamma(fl, z, rz, max(math.hypot(rx - x, ry - y), l1))
        return self.finisher(n, gamma_rate(fl, gamma_d, gamma), omega3, gamma_d, los - eta_p)


@dataclass(frozen=True)
class FieldGains:
    """The vector field's gains: ``chi_inf`` (rad, in (0, pi/2]), ``k_line`` (1/units),
    ``k_orbit`` (dimensionless)."""

    chi_inf: float
    k_line: float
    k_orbit: float


def line_field(chi_q: float, e: float, chi: float, speed: float, g: FieldGains):
    """The straight-line field: ``(chi_d, its rate along the motion)``."""
    scale = g.chi_inf * 2.0 / math.pi
    chi_d = chi_q - scale * math.atan(g.k_line * e)
    rate = -scale * g.k_line / (1.0 + (g.k_line * e) ** 2) * speed * math.sin(chi - chi_q)
    return chi_d, rate


def orbit_field(center, rho: float, direction: float, q, chi: float, speed: float,
                g: FieldGains):  # fmt: skip
    """The orbit field about ``center`` (radius ``rho``, ``direction`` +1 clockwise from
    above): ``(chi_d, its rate along the motion)``."""
    dx, dy = q[0] - center[0], q[1] - center[1]
    d = max(math.hypot(dx, dy), 1e-9)
    bearing = math.atan2(dy, dx)
    t = g.k_orbit * (d - rho) / rho
    chi_d = bearing + direction * (math.pi / 2 + math.atan(t))
    rate = speed * math.sin(chi - bearing) / d + direction * g.k_orbit / rho * speed * math.cos(
        chi - bearing
    ) / (1.0 + t * t)
    return chi_d, rate


@dataclass(eq=False)
class VectorFieldLaw(_Follower):
    """``vector-field``: see the module docstring."""

    gains: FieldGains

    def __call__(self, n: Sequence[float]) -> Command:
        x, y, z, _, gamma, chi = n
        fl, g = self.fl, self.gains
        s = self.progress(n)
        seg, _ = self.path.segment_at(s)
        if seg.kappa == 0.0:
            c = seg.course
            e = (x - seg.start[0]) * -math.sin(c) + (y - seg.start[1]) * math.cos(c)
            chi_d, ff = line_field(c, e, chi, fl.speed, g)
        else:
            direction = math.copysign(1.0, seg.kappa)
            chi_d, ff = orbit_field(seg.center, 1.0 / abs(seg.kappa), direction, (x, y), chi,
                                    fl.speed, g)  # fmt: skip
        ahead = fl.turn_radius
        gamma_d = altitude_gamma(fl, z, self.path.altitude(s + ahead), ahead)
        omega3 = course_rate(fl, chi_d, chi, ff)
        return self.finisher(n, gamma_rate(fl, gamma_d, gamma), omega3, gamma_d, chi_d)


def l1_law(
    scenario: Scenario,
    vehicle: VehicleLimits | None = None,
    *,
    path: Path | None = None,
    l1_distance: float | None = None,
) -> L1Law:
    """``l1`` for ``scenario`` and ``vehicle``: ``path`` (default :func:`default_path`),
    ``l1_distance`` (units; default ``2 V / K``, about 1.05 minimum turn radii)."""
    fl = flight_of(vehicle)
    l1 = l1_distance if l1_distance is not None else default_l1(fl)
    return L1Law(path or default_path(scenario, fl), fl, Finisher(scenario, fl), l1)


def vector_field_law(
    scenario: Scenario,
    vehicle: VehicleLimits | None = None,
    *,
    path: Path | None = None,
    chi_inf: float = math.radians(60.0),
    k_line: float | None = None,
    k_orbit: float = 2.0,
) -> VectorFieldLaw:
    """``vector-field`` for ``scenario`` and ``vehicle``: ``path`` (default
    :func:`default_path`), ``chi_inf`` (rad), ``k_line`` (1/units, default one over the
    minimum turn radius), ``k_orbit``."""
    fl = flight_of(vehicle)
    gains = FieldGains(chi_inf, k_line if k_line is not None else 1.0 / fl.turn_radius, k_orbit)
    return VectorFieldLaw(path or default_path(scenario, fl), fl, Finisher(scenario, fl), gains)
