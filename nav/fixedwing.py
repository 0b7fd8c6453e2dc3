r"""``dnf-fixedwing``: a guidance law on the dipolar navigation function V of eq. (3) that a
constant-speed, turn-limited aircraft can fly (docs/dnf-fixedwing.md).

The paper's law (eq. 4) asks for what only its vehicle can do: a speed ``u ~ |grad V|^2``
that vanishes at the target, reversing on the front side, and turning on the spot. This law
keeps V -- its dipolar term, obstacle and boundary terms -- as the only source of guidance
and changes how it is flown:

* **direction** -- the unit field ``f = -grad V / |grad V|``: its field lines avoid the
  obstacles and the boundary (V = 1 there) and arrive at the target along its axis (the
  dipolar term ``H_nh``).
* **speed** -- the vehicle's cruise, constant (no ``u ~ |grad V|^2``, never negative,
  ``backwards`` never set): a fixed-wing holds its speed.
* **course and flight path** -- the course ``chi_d`` and flight-path angle ``gamma_d`` of
  ``f``; the rates fed forward from the curvature of the field line along ``f``,
  ``kappa = (df/dn1) f = -(I - f f^T) (grad^2 V) f / |grad V|`` (the analytic Hessian,
  :meth:`nav.navfun.DipolarNavigationFunction.hessian`, evaluated per call on plain floats
  by its one-point twin ``scalar_hessian``), plus a proportional term, both
  within the turn-rate cap and the climb/descent limits by construction.
* **terminal shaping: the approach gate** -- a dipole's field lines arrive curved: a line
  through the capture sphere of radius ``r_c`` at angle ``theta`` from the axis crosses it
  about ``1.5 theta`` off the axis heading. Only lines that are already close to the axis a
  few turn radii out arrive aligned. The law therefore flies the field of V with its target
  moved back along the axis to a gate ``D = GATE_TURN_RADII * R_min`` behind the target
  (``V_g``, the same obstacles and boundary), whose lines arrive at the gate along the axis;
  past the gate, near the axis, it flies the field of the scenario's own V, whose lines from
  there reach the target nearly straight. ``D`` is shortened where an obstacle stands on the
  axis segment behind the target.
* **flight-path limit** -- ``|gamma_d| <= min(max_climb, max_descent)``: the symmetric
  limit is what the finish line tolerates at the target (its gamma tolerance is the smaller
  of the two), so that the aircraft arrives within it whenever it arrives.
* **the level course** -- an aircraft climbs a few degrees but turns freely, so it closes a
  vertical offset from the axis far more slowly than a lateral one. Near the target the 3-D
  field of a point above or below the axis points mostly down or up, and its horizontal
  part -- the course -- swings with small lateral offsets (the captures 20-35 deg off
  heading, all at the gamma limit, of the first cut). The course is therefore taken from
  the field at the same (x, y) at the target's altitude, wherever the vertical column
  between the two stays a minimum turn radius clear of every obstacle (there the
  obstacle terms are the same at both altitudes to within that margin); elsewhere from the
  field at the vehicle itself. The flight-path demand is always the field's at the vehicle.
* **the altitude budget** -- when the altitude error to the target needs at least
  ``ALTITUDE_BUDGET`` of the flight-path limit over the shortest horizontal path left
  (through the gate), the elevation demand is the whole limit towards the target's
  altitude: the field does not know how little an aircraft can climb, and an aircraft that
  leaves the vertical correction to the field's own pace passes above or below the capture
  sphere.
* **the helix** -- where even the whole limit cannot close it (more than ``HELIX_ENTRY`` of
  the limit over the shortest path left: the Dubins airplane's high-altitude case, which
  calls for a helix), the law climbs or descends at the limit on a circle of radius
  ``HELIX_RADIUS * R_min`` tangent to its course, on a side whose column -- the circle at
  every altitude between the vehicle's and the target's -- stays a minimum turn radius clear
  of every obstacle and of the boundary (the side with more room; no clear side: the budget
  as before). It leaves the helix once the error needs no more than ``ALTITUDE_BUDGET`` of
  the limit (the hysteresis between the two thresholds: no chattering at the switch), and
  the budget closes the rest.
* **the turn side** -- a course error beyond ``TURN_CHECK`` is a turn of a minimum turn
  radius or more; the short way round is the proportional law's, but where the short way's
  circle (a minimum-radius turn from the vehicle, at its altitude) does not stay
  ``GATE_CLEARANCE`` clear of the boundary and the obstacles while the long way's does, the law
  turns the long way: its course demand is then ``TURN_CHECK`` to that side of the vehicle's
  course (so that the guidance adapter, which turns the short way to a demand, turns that
  way too), held until the field's error is within ``TURN_CHECK`` again.
* **the capture sphere's guard** -- near the target (within ``GUARD_ENTRY`` turn radii
  past the gate's distance, let go beyond ``GUARD_EXIT``), ``V_g`` holds the target's
  capture sphere (the finish line's radius) as one more obstacle, so that its lines to the
  gate go round the target instead of through it: a vehicle that comes from beside or in
  front of the target is not captured on its way to the gate, misaligned. The guard's term
  has a bounded reach (``GUARD_REACH`` turn radii): the paper's obstacle term near the
  sphere, nearly a constant beyond, where the unbounded one, growing as ``|p - p_t|^2``,
  pushed the field away from the target at the guard's own entry (a limit cycle across its
  hysteresis). Far from the target the gate's field is the plain ``V_g``: one more
  obstacle term multiplies V's obstacle product, which flattens the field far away
  (gradients of 1e-7 where the vehicle then wanders). ``V`` itself (the final approach) is
  the scenario's.

With ``vehicle = None`` (the paper's kinematic model) the law flies a vehicle with the
defaults ``KINEMATIC_*`` (the c172p's numbers).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from nav.control import Command, clamp, wrap_angle
from nav.finish import DEFAULT_CAPTURE_RADIUS, finish_line
from nav.navfun import DipolarNavigationFunction
from nav.workspace import Obstacle

if TYPE_CHECKING:
    from nav.law import VehicleLimits
    from nav.scenario import Scenario

GATE_TURN_RADII = 3.5
"""Gate distance behind the target, in minimum turn radii."""
FINAL_CONE = 0.5
"""Final mode: within ``FINAL_CONE * D`` of the axis between the gate and the target."""
PROPORTIONAL_REGION = math.radians(30.0)
"""Course (and flight-path) error at which the proportional rate reaches the cap (as the
guidance adapter's latched lateral law)."""
ALTITUDE_BUDGET = 0.8
"""Share of the flight-path limit at which the altitude budget takes over the elevation."""
GATE_CLEARANCE = 2.0
"""Margin (units) kept between the axis segment behind the target and an obstacle."""
HELIX_ENTRY = 1.0
"""The altitude error's share of the flight-path limit (over the shortest path left) above
which no path through the gate closes it: the helix takes over (the Dubins airplane's
high-altitude case)."""
HELIX_RADIUS = 1.5
"""The helix's radius, in minimum turn radii (a third of the turn rate left to hold it)."""
TURN_CHECK = math.radians(90.0)
"""Course error beyond which the law checks the turn it is about to make (the turn side)."""
GUARD_ENTRY, GUARD_EXIT = 3.0, 4.0
"""The capture sphere's guard holds within ``D + GUARD_ENTRY R_min`` of the target and is let
go beyond ``D + GUARD_EXIT R_min`` (hysteresis): turn radii past the gate."""
GUARD_REACH = 3.5
"""The guard's reach, in minimum turn radii (the gate's distance): its term is the capture
sphere's obstacle term of bounded reach (:mod:`nav.navfun`), the paper's within about that
distance of the sphere, beyond it nearly a constant. Unbounded, the term grows as ``|p -
p_t|^2`` and its push away from the target with it: at the guard's entry, ``D + 3 R_min``
out, it outweighed the gate's pull on ``paper.toml``'s field and the c172p circled there,
guarded field outwards, unguarded inwards, for 600 s (docs/dnf-fixedwing.md, choice 11)."""

KINEMATIC_SPEED = 1.5
KINEMATIC_TURN_RATE = math.radians(10.0)
KINEMATIC_GAMMA = math.radians(5.0)
"""The vehicle flown on the kinematic model (no limits given): the c172p's cruise (units/s),
turn-rate cap and climb at 36 m per unit, rounded."""


@dataclass(frozen=True)
class FixedWingParams:
    """The law's parameters, all from the vehicle's envelope (units, rad, s).

    Attributes
    ----------
    speed : the commanded speed (the cruise).
    max_turn_rate : course-rate cap.
    max_gamma : symmetric flight-path-angle limit ``min(max_climb, max_descent)``.
    gate_distance : D, the gate's distance behind the target along its axis.
    turn_radius : the minimum turn radius at ``speed``.
    """

    speed: float
    max_turn_rate: float
    max_gamma: float
    gate_distance: float
    turn_radius: float


def gate_distance(nf: DipolarNavigationFunction, preferred: float) -> float:
    """The largest ``D <= preferred`` whose axis segment behind the target
    ``[n_1d - D J_Id, n_1d]`` stays ``GATE_CLEARANCE`` clear of every obstacle (vehicle
    radius included)."""
    target = np.asarray(nf.target_ned, dtype=float)
    axis = nf.target_axis
    r = nf.workspace.vehicle_radius
    d = preferred
    for ob in nf.workspace.obstacles:
        rel = np.asarray(ob.center_ned, dtype=float) - target
        s = -float(rel @ axis)  # distance behind the target of the obstacle's foot point
        lateral2 = float(rel @ rel) - s * s
        reach2 = (r + ob.radius + GATE_CLEARANCE) ** 2 - lateral2
        if reach2 > 0.0:  # the axis passes through the obstacle's clearance sphere
            entry = s - math.sqrt(reach2)
            if entry > 0.0:
                d = min(d, entry)
    return max(d, 0.0)


def params_of(nf: DipolarNavigationFunction, vehicle: VehicleLimits | None) -> FixedWingParams:
    """The law's parameters for ``vehicle`` on the field ``nf`` (``None``: the kinematic
    defaults)."""
    if vehicle is None:
        speed, rate, gamma = KINEMATIC_SPEED, KINEMATIC_TURN_RATE, KINEMATIC_GAMMA
        radius = speed / rate
    else:
        speed, rate, radius = vehicle.cruise_speed, vehicle.max_turn_rate, vehicle.min_turn_radius
        gamma = min(vehicle.max_climb, vehicle.max_descent)
    return FixedWingParams(speed, rate, gamma, gate_distance(nf, GATE_TURN_RADII * radius), radius)


@dataclass(frozen=True)
class FieldDemand:
    """The unit field at a point and what it asks of the vehicle (rad, rad/s per unit/s)."""

    direction: np.ndarray  # f = -grad V / |grad V|, (3,)
    course: float
    gamma: float
    course_curvature: float  # d chi / ds along f, rad/unit
    gamma_curvature: float  # d gamma / ds along f, rad/unit


ScalarField = Callable[[float, float, float], tuple[float, ...]]
"""V, grad V and the Hessian's six entries at one point
(:meth:`nav.navfun.DipolarNavigationFunction.scalar_hessian`)."""


def unit_field(
    field: ScalarField, x: float, y: float, z: float
) -> tuple[float, float, float, float, float, float, float] | None:
    """:class:`FieldDemand`'s numbers on plain floats, ``(f_x, f_y, f_z, course, gamma,
    course_curvature, gamma_curvature)``, of the scalar field ``field`` at ``(x, y, z)``
    (units), or ``None`` where grad V vanishes (the target, outside free space): the law's
    per-call path."""
    _, gx, gy, gz, hxx, hxy, hxz, hyy, hyz, hzz = field(x, y, z)
    norm = math.sqrt(gx * gx + gy * gy + gz * gz)
    if norm == 0.0 or not math.isfinite(norm):
        return None
    fx, fy, fz = -gx / norm, -gy / norm, -gz / norm
    # kappa = (df/dn1) f = -(I - f f^T) (grad^2 V) f / |grad V|
    hx = hxx * fx + hxy * fy + hxz * fz
    hy = hxy * fx + hyy * fy + hyz * fz
    hz = hxz * fx + hyz * fy + hzz * fz
    fhf = hx * fx + hy * fy + hz * fz
    kx, ky, kz = -(hx - fx * fhf) / norm, -(hy - fy * fhf) / norm, -(hz - fz * fhf) / norm
    horizontal2 = fx * fx + fy * fy
    horizontal = math.sqrt(horizontal2)
    if horizontal2 > 1e-12:
        course = math.atan2(fy, fx)
        course_curvature = (fx * ky - fy * kx) / horizontal2
        gamma_curvature = -kz / horizontal
    else:  # the field points straight up or down: no course
        course, course_curvature, gamma_curvature = math.nan, 0.0, 0.0
    return fx, fy, fz, course, math.atan2(-fz, horizontal), course_curvature, gamma_curvature


def field_demand(nf: DipolarNavigationFunction, p_ned: Sequence[float]) -> FieldDemand | None:
    """The unit field of ``nf`` at ``p_ned`` (units) with its curvature along itself, or
    ``None`` where grad V vanishes (the target, outside free space)."""
    demand = unit_field(nf.scalar_hessian(), *(float(c) for c in p_ned))
    if demand is None:
        return None
    fx, fy, fz, *angles = demand
    return FieldDemand(np.array([fx, fy, fz]), *angles)


class FixedWingLaw:
    """The law of one scenario and vehicle: ``law(n) -> Command`` (see the module docstring).

    Its state is the helix being flown (``helix``: ``(centre_x, centre_y, side)`` or
    ``None``), the turn side it holds (``turn``: +1 right, -1 left, or ``None``) and
    whether the capture sphere's guard holds (``guarded``); the command depends on these and
    ``n`` only. What depends on neither (the fields' constants, the gate, the obstacles'
    column reach) is computed here, once. One instance flies one flight (a rung makes its
    own).
    """

    def __init__(self, nf: DipolarNavigationFunction, params: FixedWingParams, k_phi1: float,
                 capture_radius: float = DEFAULT_CAPTURE_RADIUS):  # fmt: skip
        self.nf = nf
        self.params = params
        self.k_phi1 = k_phi1
        d = params.gate_distance
        gate = np.asarray(nf.target_ned) - d * nf.target_axis
        ws = nf.workspace
        guard = Obstacle(tuple(float(c) for c in nf.target_ned), capture_radius)
        self.open_gate_nf = replace(nf, target_ned=tuple(float(c) for c in gate))
        # the obstacles keep the field's reach (nav.navfun: None, the paper's, by default);
        # the guard's term reaches GUARD_REACH turn radii whatever the field's reach
        guard_reach = GUARD_REACH * params.turn_radius
        self.gate_nf = replace(self.open_gate_nf, reach=(*nf.obstacle_reach, guard_reach),
                               workspace=replace(ws, obstacles=(*ws.obstacles, guard)))  # fmt: skip
        self._field = nf.scalar_hessian()
        self._gate_field = self.gate_nf.scalar_hessian()
        self._open_gate_field = self.open_gate_nf.scalar_hessian()
        r = params.turn_radius
        self._guard_in2, self._guard_out2 = (d + GUARD_ENTRY * r) ** 2, (d + GUARD_EXIT * r) ** 2
        self.guarded = False
        self._v_and_gradient = nf.scalar_gradient()  # the logged V and grad V
        self._k_rate = params.max_turn_rate / PROPORTIONAL_REGION  # the proportional gain
        self._target = tuple(float(c) for c in nf.target_ned)
        self._axis = (math.cos(nf.target_azimuth), math.sin(nf.target_azimuth))
        self._obstacles = tuple(
            (*(float(c) for c in o.center_ned),
             (o.radius + ws.vehicle_radius + params.turn_radius) ** 2)
            for o in ws.obstacles
        )  # fmt: skip
        self.helix: tuple[float, float, float] | None = None
        self.turn: float | None = None

    def _final(self, dx: float, dy: float, dz: float) -> bool:
        """Between the gate and the target within ``FINAL_CONE * D`` of the axis, at
        ``(dx, dy, dz)`` from the target."""
        d = self.params.gate_distance
        jx, jy = self._axis
        x = dx * jx + dy * jy
        off_axis = math.sqrt(max(dx * dx + dy * dy + dz * dz - x * x, 0.0))
        return -d <= x <= 0.0 and off_axis <= FINAL_CONE * d

    def field_for(self, p_ned: Sequence[float]) -> DipolarNavigationFunction:
        """The field a law that holds no guard yet flies at ``p_ned``: the scenario's V
        between the gate and the target within ``FINAL_CONE * D`` of the axis, elsewhere the
        gate's V_g, with the capture sphere's guard within its entry distance."""
        tx, ty, tz = self._target
        x, y, z = (float(c) for c in p_ned)
        dx, dy, dz = x - tx, y - ty, z - tz
        if self._final(dx, dy, dz):
            return self.nf
        return self.gate_nf if dx * dx + dy * dy + dz * dz < self._guard_in2 else self.open_gate_nf

    def _altitude_budget(self, dx: float, dy: float, dz: float, to_gate: bool) -> float:
        """The flight-path angle that closes the altitude error ``dz`` to the target over the
        shortest horizontal path left from ``(dx, dy, dz)`` (from the target; through the gate
        when flying to it), rad (> 0: climb)."""
        d = self.params.gate_distance
        if to_gate:
            jx, jy = self._axis
            dx, dy = dx + d * jx, dy + d * jy
        left = math.hypot(dx, dy) + (d if to_gate else 0.0)
        return math.atan2(dz, max(left, 1e-9))

    def _column_clear(self, x: float, y: float, z: float) -> bool:
        """The vertical segment from ``(x, y, z)`` to the target's altitude stays a minimum
        turn radius clear of every obstacle (vehicle radius included)."""
        zt = self._target[2]
        lo, hi = min(z, zt), max(z, zt)
        for cx, cy, cz, reach2 in self._obstacles:
            dz = cz - clamp(cz, lo, hi)
            if (x - cx) ** 2 + (y - cy) ** 2 + dz * dz < reach2:
                return False
        return True

    def _circle_room(self, cx: float, cy: float, radius: float, lo: float, hi: float,
                     margin: float) -> float:  # fmt: skip
        """How far (units) the circle of centre ``(cx, cy)`` and ``radius``, at every
        altitude between ``lo`` and ``hi``, stays outside every obstacle's reach (radius,
        vehicle radius and ``margin``) and inside the boundary less the same; < 0: not
        clear."""
        ws = self.gate_nf.workspace  # the capture sphere's guard included
        far = math.hypot(math.hypot(cx, cy) + radius, max(abs(lo), abs(hi)))
        room = ws.radius - ws.vehicle_radius - margin - far
        for o in ws.obstacles:
            ox, oy, oz = o.center_ned
            ring = abs(math.hypot(ox - cx, oy - cy) - radius)
            dz = oz - clamp(oz, lo, hi)
            room = min(room, math.hypot(ring, dz) - o.radius - ws.vehicle_radius - margin)
        return room

    @staticmethod
    def _tangent_centre(x: float, y: float, course: float, radius: float,
                        side: float) -> tuple[float, float]:  # fmt: skip
        """The centre of the circle of ``radius`` tangent to ``course`` at ``(x, y)``, to
        its right (``side = +1``, course increasing) or left (``-1``)."""
        return x - side * radius * math.sin(course), y + side * radius * math.cos(course)

    def _update_helix(self, x: float, y: float, z: float, course: float, need: float) -> None:
        """Enter the helix (``need`` above :data:`HELIX_ENTRY`, a side clear) or leave it
        (``need`` at most :data:`ALTITUDE_BUDGET`)."""
        if self.helix is not None:
            if need <= ALTITUDE_BUDGET:
                self.helix = None
            return
        if need <= HELIX_ENTRY:
            return
        radius = HELIX_RADIUS * self.params.turn_radius
        sides = []
        lo, hi = min(z, self._target[2]), max(z, self._target[2])
        for side in (1.0, -1.0):  # right of the course (course increasing), left
            cx, cy = self._tangent_centre(x, y, course, radius, side)
            room = self._circle_room(cx, cy, radius, lo, hi, self.params.turn_radius)
            sides.append((room, cx, cy, side))
        room, cx, cy, side = max(sides)
        if room >= 0.0:
            self.helix = (cx, cy, side)

    def _turn_side(self, x: float, y: float, z: float, course: float, error: float) -> None:
        """Hold the long way round (``turn``) where the short way's circle is not clear and
        the long way's is; release within :data:`TURN_CHECK` of the field's course."""
        if abs(error) <= TURN_CHECK:
            self.turn = None
            return
        if self.turn is not None:
            return
        radius = self.params.turn_radius
        room = {}
        for side in (1.0, -1.0):
            cx, cy = self._tangent_centre(x, y, course, radius, side)
            room[side] = self._circle_room(cx, cy, radius, z, z, GATE_CLEARANCE)
        short = math.copysign(1.0, error)
        if room[short] < 0.0 <= room[-short]:
            self.turn = -short

    def _helix_command(self, x: float, y: float) -> tuple[float, float]:
        """``(course demand, its feed-forward rate)`` on the helix: the circle's tangent,
        turned towards the circle by the radial error (``atan(2 (rho - R) / R)``)."""
        cx, cy, side = self.helix  # type: ignore[misc]
        radius = HELIX_RADIUS * self.params.turn_radius
        rho = math.hypot(x - cx, y - cy)
        bearing = math.atan2(y - cy, x - cx)
        chi = bearing + side * (math.pi / 2 + math.atan(2.0 * (rho - radius) / radius))
        return wrap_angle(chi), side * self.params.speed / radius

    def __call__(self, n: Sequence[float]) -> Command:
        x, y, z, phi1, phi2, phi3 = n
        prm = self.params
        tx, ty, tz = self._target
        dx, dy, dz = x - tx, y - ty, z - tz
        final = self._final(dx, dy, dz)
        budget = self._altitude_budget(dx, dy, dz, not final)
        self._update_helix(x, y, z, phi3, abs(budget) / prm.max_gamma)
        r2 = dx * dx + dy * dy + dz * dz
        if r2 < self._guard_in2:
            self.guarded = True
        elif r2 > self._guard_out2:
            self.guarded = False
        field = self._field if final else (
            self._gate_field if self.guarded else self._open_gate_field)  # fmt: skip
        # on the helix the field is not flown: its course is the circle's
        demand = None if self.helix is not None else unit_field(field, x, y, z)
        if demand is not None:
            _, _, _, course, gamma, course_curvature, gamma_curvature = demand
            if self._column_clear(x, y, z):  # the level course
                level = unit_field(field, x, y, tz)
                if level is not None and not math.isnan(level[3]):
                    course, course_curvature = level[3], level[5]
        cap, gmax, k_rate = prm.max_turn_rate, prm.max_gamma, self._k_rate
        if self.helix is not None:
            chi_d, ff_chi = self._helix_command(x, y)
            gamma_d, ff_gamma = math.copysign(gmax, budget), 0.0
        elif demand is None or math.isnan(course):
            chi_d, gamma_d, ff_chi, ff_gamma = phi3, 0.0, 0.0, 0.0
        else:
            chi_d = course
            ff_chi = prm.speed * course_curvature
            self._turn_side(x, y, z, phi3, wrap_angle(course - phi3))
            if self.turn is not None:  # the long way round
                chi_d, ff_chi = wrap_angle(phi3 + self.turn * TURN_CHECK), 0.0
            if abs(budget) >= ALTITUDE_BUDGET * gmax:  # all the climb (descent) it has
                gamma_d, ff_gamma = math.copysign(gmax, budget), 0.0
            else:
                gamma_d = clamp(gamma, -gmax, gmax)
                ff_gamma = prm.speed * gamma_curvature if abs(gamma) < gmax else 0.0
        omega3 = clamp(ff_chi + k_rate * wrap_angle(chi_d - phi3), -cap, cap)
        omega2 = clamp(ff_gamma + k_rate * wrap_angle(gamma_d - phi2), -cap, cap)
        # the elevation stays within the limit: no rate that would carry it past
        omega2 = clamp(omega2, (-gmax - phi2) * k_rate, (gmax - phi2) * k_rate)
        v, v_x, v_y, v_z = self._v_and_gradient(x, y, z)
        jx, jy = self._axis
        return Command(
            prm.speed,
            self.k_phi1 * wrap_angle(-phi1),  # wings level: the bank is the adapter's
            omega2, omega3,
            0.0, gamma_d, chi_d,
            v, v_x, v_y, v_z,
            dx * jx + dy * jy,
            prm.speed,
            0.0,
        )  # fmt: skip


def fixedwing_law(scenario: Scenario, vehicle: VehicleLimits | None = None, *,
                  reach_turn_radii: float | None = None) -> FixedWingLaw:  # fmt: skip
    """``dnf-fixedwing`` for ``scenario`` and ``vehicle`` (the kinematic defaults when
    ``None``); ``reach_turn_radii``: every obstacle's reach (:mod:`nav.navfun`) in minimum
    turn radii, ``None`` the paper's V (the shipped law; examples/bounded_reach.py flies
    the others)."""
    nf = DipolarNavigationFunction.from_scenario(scenario)
    params = params_of(nf, vehicle)
    if reach_turn_radii is not None:
        nf = replace(nf, reach=reach_turn_radii * params.turn_radius)
    radius = finish_line(scenario).capture_radius
    return FixedWingLaw(nf, params, scenario.control.k_phi[0], radius)
