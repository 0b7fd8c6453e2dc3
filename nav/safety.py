r"""A runtime safety layer for a fixed-wing vehicle: a backup-set filter between any law and
the vehicle (docs/safety.md states what it guarantees and under which assumptions).

The **backup set** ``S`` is the set of states ``n = (x, y, z, bank, gamma, course)`` from
which at least one *backup* stays clear, for all time, of every obstacle, the workspace's
boundary and the floor, each inflated by ``margin``. A backup is a straight *lead-in* along
the current course, ``lead`` loiter radii long (:data:`LEADS`: 0, 1, 2 or 3), then a
*loiter*: a circle over ground, tangent to the course at the lead-in's end, turned to the
right (``side = +1``, course increasing) or to the left (``-1``) at the vehicle's cruise
speed, levelled off from the current flight-path angle and held level:

* **radius**: in calm air ``R = radius_factor * R_min`` (``R_min = V / omega_max``). In a
  steady horizontal wind ``w`` an air-relative turn drifts (a trochoid, ``w T`` further
  downwind every turn: no trochoid is clear for all time), so the loiter is a circle *over
  ground*, flown with a varying bank. On it the heading rate is ``psi_dot = V_g^2 /
  (R V cos(crab))`` (the adapter's ``chi_dot = psi_dot V cos(crab) / V_g``,
  :mod:`fdm_bridge.guidance`). With ``a = V cos(crab) = sqrt(V^2 - w^2 sin^2(chi - chi_w))``
  and ``c = cos(chi - chi_w)`` (``chi_w``: the direction the wind blows to), ``V_g = a + w
  c`` and ``psi_dot R = (a + w c)^2 / a``, which grows with ``c`` on ``[0, 1]`` and is
  smaller at ``-c`` than at ``c``: its largest value is downwind, ``(V + w)^2 / V``. The
  circle is flown within ``omega_max / radius_factor`` at every point iff ``R >=
  radius_factor R_min (1 + w/V)^2`` (:func:`loiter_radius`, the classic turn-around-a-point
  bank ``tan(phi) = V_g^2 / (g R)`` at its steepest, downwind);
  ``radius_factor > 1`` keeps authority to correct tracking errors.
* **altitude band**: the level-off from ``gamma`` is bounded by a first-order response of
  rate ``level_gain``: ``|dz| <= V_g,max tan|gamma| / level_gain`` (``tan`` is convex on
  ``[0, pi/2)``, so ``tan(gamma e^{-kt}) <= e^{-kt} tan(gamma)``). The loiter occupies the
  circle at every altitude between ``z`` and ``z + dz`` (a conservative band).
* **drift**: with a turn lag ``tau`` (the vehicle rolls into the turn), the circle's centre
  moves while the turn rate goes from the bank's ``r0`` to the loiter's ``omega_c``, by at
  most ``V_g,max tau |1 - r0 / omega_c|`` (:meth:`BackupFilter.drift`): the loiter is the
  circle thickened by it (0 on the envelope model, which turns at once).

A loiter's clearance is closed-form: to a sphere of centre ``c``, ``hypot(rho - R, dz) -
r_inflated`` (``rho``: horizontal distance from the loiter's centre, ``dz``: distance of
``c_z`` to the band); to the boundary, ``R_world - |farthest point|``; to the floor,
``floor_down - z_hi`` (NED down: ``z_hi`` is the band's lowest altitude); a lead-in's to a
sphere, ``hypot(d_seg, dz) - r_inflated`` (``d_seg``: the centre's horizontal distance from
the segment). A clearance ``>= 0`` of one backup is ``n in S``.

The **filter** (:class:`BackupFilter`), at every guidance sample: predict the state one
guidance period ahead under the law's command on the envelope model (cruise speed, the
command's course rate capped at ``omega_max``, its flight-path rate, the flight-path angle
within the climb limits: :meth:`BackupFilter.predict`).
If one of the prediction's backups is clear by its step bound (:func:`step_bound`: what any
motion within the envelope's clips can lose against the prediction in one period, with the
backup's lever arm ``R hypot(lead, 1)``), pass the command; otherwise store the clearest
backup from the *current* state (in ``S``: the previous sample passed) and fly it (its
lead-in, then its loiter), for ``dwell`` seconds at least and until one of the law's
prediction's backups is clear by its step bound plus ``hysteresis`` units again.

References (docs/safety.md): the backup-set method of Gurriet, Mote, Singletary, Feron &
Ames (IEEE Access 2020); the safe loiter circle as a terminal set of Schouwenaars, How &
Feron (ACC 2004); the F-16's Auto GCAS (Swihart et al., IEEE AESM 2011); the "turn around a
point" with its bank ``tan(phi) = V_g^2 / (g R cos(crab))``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from nav.backup import MAX_LEVEL_GAMMA, Loiter, loiter_radius, segment_distance, step_bound
from nav.control import Command, clamp, wrap_angle
from nav.law import VehicleLimits
from nav.sensors import PERFECT, ErrorBound

RADIAL_GAIN = 2.0  # course correction atan(RADIAL_GAIN (rho - R) / R) towards the loiter
SENSED_COURSE_TAU_S = 1.0
"""s: with sensing errors the backup's demanded course is low-passed at this time constant.
Read from a noisy position and course it jumps by a degree or two per sample; the guidance
adapter takes a jump faster than its turn-rate cap for a step, not a rate, and drops its
feed-forward of the demanded course's rate, so that the loiter is flown on the
proportional term alone: on a c172p loiter of the suite's ``sensors`` family (``train``
case 0001), a course lag of ~25 deg and 2.4 units outside the circle; low-passed at 1 s, 1.4
units (at 0.5 s, 1.5; docs/safety.md)."""
_new = tuple.__new__  # a Command without NamedTuple's keyword handling (the hot path)
SAFETY_MODES = ("none", "backup")
LEADS = (0.0, 1.0, 2.0, 3.0)
"""The backups' straight lead-ins, in loiter radii: from each state the filter knows the two
loiters tangent to its course there and the two at the end of each lead-in along it (a
larger backup set than the loiters alone: in clutter a loiter from the state itself rarely
fits, one a few radii on often does; docs/safety.md)."""


@dataclass(frozen=True)
class SafetyParams:
    """``[control] safety*`` of a scenario: the runtime safety layer (docs/safety.md).

    ``mode``: ``"none"`` (the law flies alone) or ``"backup"`` (flown under the backup
    filter on the aircraft models); ``margin``: the obstacles', boundary's and ground's
    inflation, units; ``turn_lag_s``: the aircraft's lag behind a commanded turn, s;
    ``None``: the aircraft profile's (its ``[safety]`` table, measured: docs/safety.md).
    """

    mode: str = "none"
    margin: float | None = None
    turn_lag_s: float | None = None


class BackupFilter:
    """The backup-set filter for one workspace and one vehicle (see the module docstring).

    Parameters
    ----------
    centers, radii : obstacle centres (NED, units) and radii (units, vehicle radius
        included: what the collision check uses).
    boundary_radius : the world's radius less the vehicle's, units.
    vehicle : the vehicle's limits (:class:`nav.law.VehicleLimits`).
    margin : the inflation of every obstacle, the boundary and the floor, units (at least
        the tracking bound delta plus half a period's path, docs/safety.md).
    period : the guidance period, s (the look-ahead).
    k_phi : the law's gains of eq. (4b) (they predict a ``backwards`` command's motion and
        steer the backup; the flight-path gain is the level-off rate unless ``level_gain``
        is given).
    floor_down : the lowest altitude allowed, as NED down in units (the ground below the
        workspace's origin); ``None`` for the kinematic model, which knows no ground.
    wind_units : steady wind, NED units/s: its horizontal part shapes the loiter and the
        ground speed (a vertical wind is in the state's flight-path angle over ground).
    hysteresis : how far inside ``S`` (units) the law's prediction must be before the
        backup hands back (default ``margin``).
    dwell : s, the shortest backup flown (a loiter is safe for all time, so holding it
        longer costs progress, never safety).
    radius_factor : the loiter radius over the minimum (> 1: room to correct; 1.2: the
        reduced rung tracks a loiter of 1.1 within 2 units only, docs/safety.md).
    level_gain : the first-order rate (1/s) of the level-off bound (default ``k_phi[1]``).
    g_units : the turn's gravity in units/s^2, ``eta g`` (the aircraft's turn efficiency
        ``eta`` times gravity: a bank ``phi`` turns at ``g_units tan(phi) / V``): the bank
        of the backup's ``phi1_d`` and the turn rate of the current bank (``None``: wings
        level, the kinematic model).
    turn_lag : s, the vehicle's turn-rate lag: ``integral (omega_c - r(t)) dt <= turn_lag
        (omega_c - r0)`` when the turn rate goes from ``r0`` to a demanded ``omega_c``
        without overshoot (a first-order lag's time constant; half a linear roll's time);
        0 on the envelope model, which turns at once (needs ``g_units`` when > 0).
    true_per_calibrated : the true over the calibrated airspeed at a NED down (units):
        the cruise is a calibrated airspeed, a higher true airspeed aloft, so a loiter's
        radius and the ground speeds are taken at the true cruise at the top of its band
        (:meth:`speeds_at`; :func:`loiter_radius` grows with the speed). ``None``: 1.
    leads : the backups' straight lead-ins, loiter radii (:data:`LEADS`; ``(0.0,)``: the
        loiters from the state alone).
    sensing : the bound on the sensing error of the states the filter is called with
        (:func:`nav.sensors.error_bound`; default: the true state). Every obstacle, the
        boundary and the floor are inflated by ``e_p + bias + V_g,max (latency + hold)``
        more (how far the truth may be from the sensed position, ``V_g,max`` at the top of
        the obstacle, of the world, at the floor; ``sensing_inflation``: the smallest),
        every step bound grows by the difference of two sensed states' noises
        (:func:`step_bound`), and a backup's demanded course is low-passed
        (:data:`SENSED_COURSE_TAU_S`).
    """

    def __init__(
        self,
        centers: Sequence[Sequence[float]],
        radii: Sequence[float],
        boundary_radius: float,
        vehicle: VehicleLimits,
        margin: float,
        period: float,
        k_phi: tuple[float, float, float],
        *,
        floor_down: float | None = None,
        wind_units: Sequence[float] = (0.0, 0.0, 0.0),
        hysteresis: float | None = None,
        dwell: float = 1.0,
        radius_factor: float = 1.2,
        level_gain: float | None = None,
        g_units: float | None = None,
        turn_lag: float = 0.0,
        true_per_calibrated: Callable[[float], float] | None = None,
        leads: Sequence[float] = LEADS,
        sensing: ErrorBound = PERFECT,
    ):
        if turn_lag > 0.0 and g_units is None:
            raise ValueError("turn_lag > 0 needs g_units (the turn rate of the bank)")
        if not margin >= 0.0:
            raise ValueError(f"margin: must be >= 0, got {margin}")
        if not (period > 0.0 and radius_factor >= 1.0):
            raise ValueError("period must be > 0 and radius_factor >= 1")
        if not (leads and all(lead >= 0.0 for lead in leads)):
            raise ValueError(f"leads: must be lead-ins >= 0 (loiter radii), got {leads}")
        wx, wy, wz = (float(w) for w in wind_units)
        speed = vehicle.cruise_speed
        self.wind_speed = math.hypot(wx, wy)
        self.vehicle = vehicle
        self.radius = loiter_radius(vehicle.min_turn_radius, speed, self.wind_speed,
                                    radius_factor)  # fmt: skip
        self.radius_factor = radius_factor
        self.true_per_calibrated = true_per_calibrated
        self._v_max = speed + self.wind_speed  # the largest ground speed (at the cruise)
        self.sensing = sensing
        position = sensing.position_noise + sensing.position_bias
        stale = sensing.latency_s + sensing.hold_s

        def sensed(down: float) -> float:
            """How far the truth may be from the sensed position at NED ``down``: the
            position's bound and the path flown meanwhile at that altitude's ``V_g,max``."""
            return position + self.speeds_at(down)[1] * stale if stale else position

        # each obstacle's at its top (inflated by the margin and the position's bound)
        extra = [sensed(float(c[2]) - float(r) - margin - position)
                 for c, r in zip(centers, radii, strict=True)]  # fmt: skip
        self.obstacles = tuple(
            (float(c[0]), float(c[1]), float(c[2]), float(r) + margin + e)
            for c, r, e in zip(centers, radii, extra, strict=True)
        )
        self.margin = margin
        inflations = [*extra, sensed(-boundary_radius)]  # the boundary's at the world's top
        self.boundary = boundary_radius - margin - inflations[-1]
        self.floor = math.inf
        if floor_down is not None:
            inflations.append(sensed(floor_down))
            self.floor = floor_down - margin - inflations[-1]
        self.sensing_inflation = min(inflations)
        self.period = period
        self.wind = (wx, wy, wz)
        self.k_phi = k_phi
        self.level_gain = k_phi[1] if level_gain is None else level_gain
        self.g_units = g_units
        self.turn_lag = turn_lag
        self.hysteresis = margin if hysteresis is None else hysteresis
        self.dwell = max(1, round(dwell / period))  # samples
        self._flown = 0  # samples of the current backup
        self._course: float | None = None  # the low-passed demanded course (sensing errors)
        self._smooth = 0.0 if sensing == PERFECT else period / (SENSED_COURSE_TAU_S + period)
        self.leads = tuple(sorted(float(lead) for lead in leads))
        self.loiter: Loiter | None = None  # the backup being flown (None: the law flies)

    def ground_speed(self, course: float, gamma: float = 0.0) -> tuple[float, float]:
        """(horizontal ground speed, course rate per heading rate) at ``course``: the wind
        triangle ``V cos(gamma) (cos psi, sin psi) + w`` along the course."""
        wx, wy, _ = self.wind
        c, s = math.cos(course), math.sin(course)
        v_h = self.vehicle.cruise_speed * math.cos(gamma)
        cross = -wx * s + wy * c  # the wind across the course, cancelled by the crab
        along_air = math.sqrt(max(v_h * v_h - cross * cross, 1e-12))
        v_g = along_air + wx * c + wy * s
        return v_g, along_air / v_g  # chi_dot / psi_dot = V cos(crab) / V_g

    def loiters(self, n: Sequence[float], lead: float = 0.0) -> tuple[Loiter, Loiter]:
        """The right and left loiters from state ``n`` after a straight lead-in of ``lead``
        loiter radii along its course (0: tangent to the course at the state)."""
        x, y, z, _, gamma, chi = n
        g = clamp(gamma, -MAX_LEVEL_GAMMA, MAX_LEVEL_GAMMA)
        dz = -self.speeds_at(z)[1] * math.tan(g) / self.level_gain  # a climb levels off higher
        z_lo, z_hi = (z, z + dz) if dz >= 0.0 else (z + dz, z)
        r, v_max = self.speeds_at(z_lo)
        c, s = math.cos(chi), math.sin(chi)
        x, y = x + lead * r * c, y + lead * r * s  # the circle's tangent point
        d_right, d_left = (self.drift(n[3], side, r, v_max) for side in (1.0, -1.0))
        return (
            Loiter(x - r * s, y + r * c, r, 1.0, z_lo, z_hi, z + dz, d_right, lead * r, chi),
            Loiter(x + r * s, y - r * c, r, -1.0, z_lo, z_hi, z + dz, d_left, lead * r, chi),
        )

    def backups(self, n: Sequence[float]) -> list[Loiter]:
        """Every backup from state ``n``: both loiters after each of :attr:`leads`."""
        return [loiter for lead in self.leads for loiter in self.loiters(n, lead)]

    def speeds_at(self, down: float) -> tuple[float, float]:
        """(loiter radius, largest ground speed) at NED ``down`` (units): at the true cruise
        there, ``ratio V`` (``ratio``: :attr:`true_per_calibrated`), the radius
        ``radius_factor R_min (ratio + w/V)^2`` (:func:`loiter_radius` at ``ratio V``:
        ``R_min`` grows with the square of the speed)."""
        if self.true_per_calibrated is None:
            return self.radius, self._v_max
        ratio = self.true_per_calibrated(down)
        v = self.vehicle.cruise_speed
        w = self.wind_speed
        return self.radius_factor * self.vehicle.min_turn_radius * (ratio + w / v) ** 2, (
            ratio * v + w)  # fmt: skip

    def step_bound(self, down: float, lead: float = 0.0) -> float:
        """:func:`step_bound` at NED ``down`` (units) of a backup after a lead-in of
        ``lead`` loiter radii: its lever arm is the distance ``R hypot(lead, 1)`` of its
        circle's centre from the state (a change of course turns the whole backup about
        the state's position)."""
        r, v_max = self.speeds_at(down)
        return step_bound(self.vehicle, r * math.hypot(lead, 1.0), v_max - self.wind_speed,
                          self.wind_speed, self.period, self.level_gain,
                          self.sensing)  # fmt: skip

    def best_backup(self, n: Sequence[float]) -> Loiter:
        """The clearest of :meth:`backups` from ``n``, the shorter lead-in where two are as
        clear (the one the filter flies when it overrides at ``n``)."""
        return max(self.backups(n), key=lambda lo: (self.clearance(lo), -lo.lead))

    def clearance(self, loiter: Loiter) -> float:
        """The smallest clearance (units, after the margins) of a backup -- its lead-in and
        its loiter -- to the obstacles, the boundary and the floor: ``>= 0`` iff it is clear
        for all time."""
        cx, cy, r, _, z_lo, z_hi, _, drift, lead, _ = loiter
        out = self.floor - z_hi
        zz = z_lo * z_lo if z_lo * z_lo > z_hi * z_hi else z_hi * z_hi
        far = math.hypot(cx, cy) + r + drift
        bound = self.boundary - math.sqrt(far * far + zz)
        out = bound if bound < out else out
        if lead:  # the lead-in's start is the farthest point of it the circle may not hold
            x0, y0, x1, y1 = loiter.lead_in()
            far = math.hypot(x0, y0) + drift
            bound = self.boundary - math.sqrt(far * far + zz)
            out = bound if bound < out else out
        for ox, oy, oz, rr in self.obstacles:
            dz = z_lo - oz if oz < z_lo else (oz - z_hi if oz > z_hi else 0.0)
            c = math.hypot(math.hypot(ox - cx, oy - cy) - r, dz) - rr - drift
            out = c if c < out else out
            if lead:
                c = math.hypot(segment_distance(ox, oy, x0, y0, x1, y1), dz) - rr - drift
                out = c if c < out else out
        return out

    def drift(self, bank: float, side: float, radius: float, v_max: float) -> float:
        """How far the loiter's centre may move while the vehicle rolls from its bank into
        the loiter's turn: ``V_g,max turn_lag |1 - r0 / omega_c|`` (``r0 = g tan(bank) /
        V``, ``omega_c = side V / R``, ``R`` the loiter's ``radius``, ``V_g,max`` its
        ``v_max``; docs/safety.md); 0 without a turn lag."""
        if self.turn_lag == 0.0:
            return 0.0
        v = self.vehicle.cruise_speed
        r0 = self.g_units * math.tan(clamp(bank, -MAX_LEVEL_GAMMA, MAX_LEVEL_GAMMA)) / v
        return v_max * self.turn_lag * abs(1.0 - side * r0 * radius / v)

    def set_clearance(self, n: Sequence[float]) -> float:
        """``max`` of :meth:`clearance` over :meth:`backups`: ``>= 0`` iff ``n`` is in
        ``S``."""
        return self._best(n, None, math.inf)

    def set_margin(self, n: Sequence[float], down: float, enough: float = math.inf) -> float:
        """``max`` over :meth:`backups` of the clearance less the backup's step bound at NED
        ``down`` (:meth:`step_bound`): ``>= 0`` iff at least one backup from ``n`` is clear
        by what one period of any motion within the envelope can take from it. The backups
        are tried in the order of :attr:`leads`, and the first value ``>= enough`` is
        returned (what the filter compares with a threshold needs no more)."""
        return self._best(n, down, enough)

    def _best(self, n: Sequence[float], down: float | None, enough: float) -> float:
        """``max`` over :meth:`backups` of :meth:`clearance` less its :meth:`step_bound` at
        NED ``down`` (``None``: none), or the first value ``>= enough``: :meth:`clearance`'s
        arithmetic on plain floats, both sides of a lead-in in one pass over the obstacles,
        a lead-in's bound only once it is reached (the hot path: per guidance sample; the
        segment distance written out as :func:`nav.backup.segment_distance` computes it.
        Calling :meth:`clearance` per backup instead cost 56 us a filter call against 17 us,
        5 obstacles, measured side by side)."""
        x, y, z, bank, gamma, chi = n
        g = clamp(gamma, -MAX_LEVEL_GAMMA, MAX_LEVEL_GAMMA)
        dz = -self.speeds_at(z)[1] * math.tan(g) / self.level_gain
        z_lo, z_hi = (z, z + dz) if dz >= 0.0 else (z + dz, z)
        r, v_max = self.speeds_at(z_lo)
        d_right, d_left = ((self.drift(bank, 1.0, r, v_max), self.drift(bank, -1.0, r, v_max))
                           if self.turn_lag else (0.0, 0.0))  # fmt: skip
        c, s = math.cos(chi), math.sin(chi)
        zz = z_lo * z_lo if z_lo * z_lo > z_hi * z_hi else z_hi * z_hi
        floor = self.floor - z_hi
        boundary = self.boundary
        hypot, sqrt = math.hypot, math.sqrt
        start_far = hypot(x, y)
        best = -math.inf
        bound_r = bound_0 = None
        for lead in self.leads:
            length = lead * r
            ex, ey = x + length * c, y + length * s  # the lead-in's end, the circles' tangent
            ax, ay, bx, by = ex - r * s, ey + r * c, ex + r * s, ey - r * c  # right, left
            far = hypot(ax, ay) + r + d_right
            right = boundary - sqrt(far * far + zz)
            far = hypot(bx, by) + r + d_left
            left = boundary - sqrt(far * far + zz)
            if length:  # the lead-in's start, the farthest point of it its circle may not hold
                far = start_far + d_right
                right = min(right, boundary - sqrt(far * far + zz))
                far = start_far + d_left
                left = min(left, boundary - sqrt(far * far + zz))
            right = floor if floor < right else right
            left = floor if floor < left else left
            for px, py, pz, rr in self.obstacles:
                d = z_lo - pz if pz < z_lo else (pz - z_hi if pz > z_hi else 0.0)
                cr = hypot(hypot(px - ax, py - ay) - r, d) - rr - d_right
                cl = hypot(hypot(px - bx, py - by) - r, d) - rr - d_left
                if length:
                    t = clamp((px - x) * c + (py - y) * s, 0.0, length)
                    seg = hypot(hypot(px - x - t * c, py - y - t * s), d) - rr
                    cr = seg - d_right if seg - d_right < cr else cr
                    cl = seg - d_left if seg - d_left < cl else cl
                right = cr if cr < right else right
                left = cl if cl < left else left
            value = right if right > left else left
            if down is not None:  # step_bound is linear in the lever arm: its two terms
                if bound_r is None:
                    r_b, v_b = self.speeds_at(down)
                    args = (v_b - self.wind_speed, self.wind_speed, self.period, self.level_gain,
                            self.sensing)  # fmt: skip
                    bound_0 = step_bound(self.vehicle, 0.0, *args)
                    bound_r = step_bound(self.vehicle, r_b, *args)
                value -= bound_0 + (bound_r - bound_0) * math.hypot(lead, 1.0)
            if value >= enough:
                return value
            best = value if value > best else best
        return best

    def predict(self, n: Sequence[float], cmd: Command) -> tuple[float, ...]:
        """The state one period ahead under ``cmd`` on the envelope model: the command's
        course rate ``omega3`` capped at ``max_turn_rate`` and flight-path rate ``omega2``,
        the flight-path angle kept within the climb limits, at cruise speed over ground
        (the midpoint rule over the period; its error is part of the tracking bound). A
        ``backwards`` command's rates steer the nose, not the motion: its motion (course
        ``phi3_d + pi``, flight-path angle ``-phi2_d``, as :mod:`fdm_bridge.guidance` flies
        it) is predicted at the law's gains ``k_phi``."""
        x, y, z, bank, gamma, chi = n
        lim = self.vehicle
        h = self.period
        if cmd.backwards > 0.0:
            _, k2, k3 = self.k_phi
            rate = k3 * wrap_angle(cmd.phi3_d + math.pi - chi)
            gdot = k2 * (-cmd.phi2_d - gamma)
        else:
            rate, gdot = cmd.omega3, cmd.omega2
        cap = lim.max_turn_rate
        rate = clamp(rate, -cap, cap)
        gamma_end = clamp(gamma + h * gdot, -lim.max_descent, lim.max_climb)
        chi_m, gamma_m = chi + 0.5 * h * rate, 0.5 * (gamma + gamma_end)
        v_g, _ = self.ground_speed(chi_m, gamma_m)
        return (
            x + h * v_g * math.cos(chi_m),
            y + h * v_g * math.sin(chi_m),
            z - h * v_g * math.tan(gamma_m),
            bank,
            gamma_end,
            chi + h * rate,
        )

    def __call__(self, n: Sequence[float], cmd: Command) -> tuple[Command, bool]:
        """The command to fly at state ``n`` for the law's ``cmd``, and whether the backup
        overrode it."""
        if self.loiter is None:
            if self.set_margin(self.predict(n, cmd), n[2], 0.0) >= 0.0:
                return cmd, False
            self.loiter = self.best_backup(n)
            self._flown = 0
            self._course = None
        elif self._flown >= self.dwell:  # within its dwell a backup is held unasked
            h = self.hysteresis
            if self.set_margin(self.predict(n, cmd), n[2], h) >= h:
                self.loiter = None
                return cmd, False
        self._flown += 1
        return self.backup(n, cmd), True

    def backup(self, n: Sequence[float], cmd: Command) -> Command:
        """The command that tracks the stored backup: along its lead-in (its course,
        corrected towards the line), then its loiter (course along its tangent, corrected
        towards the circle, the course rate's feed-forward); altitude held at its
        ``z_hold``. The law's diagnostics are kept."""
        loiter = self.loiter
        assert loiter is not None
        x, y, z, bank, gamma, chi = n
        cx, cy, r, side, _, _, z_hold, _, lead, course = loiter
        lim = self.vehicle
        k1, k2, k3 = self.k_phi
        turn = side
        if lead:
            x0, y0, _, _ = loiter.lead_in()
            c, s = math.cos(course), math.sin(course)
            if (x - x0) * c + (y - y0) * s < lead:  # on the lead-in: the line
                cross = (y - y0) * c - (x - x0) * s  # to its right (+) or left
                chi_d = wrap_angle(course - math.atan(RADIAL_GAIN * cross / r))
                turn = 0.0
            else:  # past it: the loiter from here on
                self.loiter = loiter = loiter._replace(lead=0.0)
        if turn:
            dx, dy = x - cx, y - cy
            radial = math.atan(RADIAL_GAIN * (math.hypot(dx, dy) - r) / r)
            chi_d = wrap_angle(math.atan2(side * dx, -side * dy) + side * radial)
        if self._smooth:  # sensing errors: a low-passed demand (SENSED_COURSE_TAU_S)
            last = chi_d if self._course is None else self._course
            chi_d = self._course = wrap_angle(last + self._smooth * wrap_angle(chi_d - last))
        v_g, air_to_ground = self.ground_speed(chi)
        cap = lim.max_turn_rate * air_to_ground  # the course rate of the heading-rate cap
        omega3 = clamp(turn * v_g / r + k3 * wrap_angle(chi_d - chi), -cap, cap)
        v = lim.cruise_speed
        gamma_d = clamp(0.25 * k2 * (z - z_hold) / v, -lim.max_descent, lim.max_climb)
        g = self.g_units
        phi1_d = 0.0 if g is None else math.atan(v * omega3 / air_to_ground / g)
        return _new(Command, (v, k1 * wrap_angle(phi1_d - bank), k2 * (gamma_d - gamma), omega3,
                              phi1_d, gamma_d, chi_d, *cmd[7:12], v, 0.0))  # fmt: skip
