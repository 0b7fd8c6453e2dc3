"""dnf-fixedwing's per-call path (plain floats, nav.navfun's scalar V, grad V and Hessian)
against the law written on the vectorised path (the (1, 3) numpy calls of
DipolarNavigationFunction.gradient/hessian it was first written with), kept here as the
reference: the same commands on random states and along a flight."""

import dataclasses
import math

import numpy as np
import pytest

import nav
from dnfsim.batch.file import load_batch
from dnfsim.batch.generator import generate
from dnfsim.models.envelope import fly_envelope
from fdm_bridge import load_profile
from fdm_bridge.setup import Setup, vehicle_limits
from nav.control import Command, clamp, wrap_angle
from nav.fixedwing import (
    ALTITUDE_BUDGET,
    FINAL_CONE,
    GATE_CLEARANCE,
    GUARD_ENTRY,
    HELIX_ENTRY,
    HELIX_RADIUS,
    PROPORTIONAL_REGION,
    TURN_CHECK,
    FixedWingLaw,
)
from nav.law import make_law
from tests.conftest import ROOT

ATOL, RTOL = 1e-10, 1e-10
"""Largest difference of any field of the command: absolute (rad, rad/s, units, 1/units) or
relative. The scalar field is bit-identical to the one-point numpy calls; numpy's 3x3
matrix-vector product (the curvature's H f) uses fused multiply-adds, which plain Python
floats cannot, so the feed-forward rates differ in the last bits (measured on 19 386 states,
12 510 random ones and the 6 876 of two envelope flights: 2.5e-13 rad/s at most; every other
field bit-identical), more near the target and the gate, where the field line's curvature
grows as 1 / distance (8e-11 relative at 8e-6 units from the gate). V_g's guard about the
capture sphere (an obstacle there) bends its lines near the target, and inside the sphere
(where no flight goes on: it ends at the capture) its terms grow steeply: 2.7e-11 rad/s
absolute at most on the random states, against 2.5e-13 of the law without it."""


def _vectorised_demand(nf: nav.DipolarNavigationFunction, p: np.ndarray):
    """(course, gamma, course curvature, gamma curvature) of the unit field from the (1, 3)
    numpy calls, or None where grad V vanishes."""
    grad = nf.gradient(p)[0]
    norm = float(np.linalg.norm(grad))
    if norm == 0.0 or not math.isfinite(norm):
        return None
    f = -grad / norm
    hess = nf.hessian(p)[0]
    kappa = -(hess @ f - f * float(f @ hess @ f)) / norm  # (I - f f^T) H f / |grad V|
    horizontal2 = f[0] * f[0] + f[1] * f[1]
    horizontal = math.sqrt(horizontal2)
    if horizontal2 > 1e-12:
        course = math.atan2(f[1], f[0])
        course_curvature = (f[0] * kappa[1] - f[1] * kappa[0]) / horizontal2
        gamma_curvature = -kappa[2] / horizontal
    else:
        course, course_curvature, gamma_curvature = math.nan, 0.0, 0.0
    return course, math.atan2(-f[2], horizontal), course_curvature, gamma_curvature


def _column_clear(law: FixedWingLaw, x: float, y: float, z: float) -> bool:
    ws, zt = law.nf.workspace, law.nf.target_ned[2]
    lo, hi = min(z, zt), max(z, zt)
    for o in ws.obstacles:
        cx, cy, cz = o.center_ned
        reach = o.radius + ws.vehicle_radius + law.params.turn_radius
        dz = cz - clamp(cz, lo, hi)
        if (x - cx) ** 2 + (y - cy) ** 2 + dz * dz < reach * reach:
            return False
    return True


def _room(law: FixedWingLaw, centre: np.ndarray, radius: float, band: np.ndarray,
          margin: float) -> float:  # fmt: skip
    """How far a circle (at every altitude of ``band``) stays clear of the obstacles and
    the boundary, each inflated by the vehicle radius and ``margin`` (on arrays); the
    obstacles are V_g's: the scenario's and the capture sphere's guard."""
    ws = law.gate_nf.workspace
    world = ws.radius - ws.vehicle_radius - margin
    room = world - math.hypot(float(np.linalg.norm(centre)) + radius, float(abs(band).max()))
    for o in ws.obstacles:
        c = np.asarray(o.center_ned, dtype=float)
        ring = abs(float(np.linalg.norm(c[:2] - centre)) - radius)
        dz = c[2] - np.clip(c[2], *band)
        room = min(room, math.hypot(ring, dz) - (o.radius + ws.vehicle_radius + margin))
    return room


def _centre(p: np.ndarray, course: float, radius: float, side: float) -> np.ndarray:
    return p[:2] + side * radius * np.array([-math.sin(course), math.cos(course)])


def _helix_entered(law: FixedWingLaw, p: np.ndarray, course: float, need: float):
    """The helix a law with no helix enters at ``p`` (centre (2,), side) or ``None``: the
    side whose column has more room, if it is clear (on arrays)."""
    if need <= HELIX_ENTRY:
        return None
    zt, r_min = law.nf.target_ned[2], law.params.turn_radius
    radius = HELIX_RADIUS * r_min
    band = np.array([min(p[2], zt), max(p[2], zt)])
    rooms = [(_room(law, _centre(p, course, radius, s), radius, band, r_min), s)
             for s in (1.0, -1.0)]  # fmt: skip
    room, side = max(rooms)
    return (_centre(p, course, radius, side), side) if room >= 0.0 else None


def _long_way(law: FixedWingLaw, p: np.ndarray, course: float, error: float) -> float | None:
    """The side a law holding no turn turns to the long way round, or ``None``."""
    if abs(error) <= TURN_CHECK:
        return None
    r = law.params.turn_radius
    band = np.array([p[2], p[2]])
    room = {s: _room(law, _centre(p, course, r, s), r, band, GATE_CLEARANCE) for s in (1, -1)}
    short = 1 if error > 0 else -1
    return float(-short) if room[short] < 0.0 <= room[-short] else None


def reference_command(law: FixedWingLaw, n) -> Command:
    """The law of nav.fixedwing's module docstring on numpy arrays (its first
    implementation; it logged V and grad V from the scalar path already), from a law that
    flies no helix yet."""
    x, y, z, phi1, phi2, phi3 = n
    prm, nf = law.params, law.nf
    target, axis = np.asarray(nf.target_ned, dtype=float), nf.target_axis
    p = np.array([x, y, z], dtype=float)
    d = prm.gate_distance
    rel = p - target
    along = float(rel @ axis)
    off_axis = math.sqrt(max(float(rel @ rel) - along * along, 0.0))
    final = -d <= along <= 0.0 and off_axis <= FINAL_CONE * d
    reach = d + GUARD_ENTRY * prm.turn_radius  # the capture sphere's guard, from a fresh law
    field = nf if final else (law.gate_nf if float(rel @ rel) < reach**2 else law.open_gate_nf)
    demand = _vectorised_demand(field, p)
    if demand is not None and _column_clear(law, x, y, z):
        level = _vectorised_demand(field, np.array([x, y, target[2]]))
        if level is not None and not math.isnan(level[0]):
            demand = (level[0], demand[1], level[2], demand[3])
    cap, gmax = prm.max_turn_rate, prm.max_gamma
    k_rate = cap / PROPORTIONAL_REGION
    to = rel + d * axis if not final else rel
    left = math.hypot(to[0], to[1]) + (d if not final else 0.0)
    budget = math.atan2(to[2], max(left, 1e-9))
    helix = _helix_entered(law, p, phi3, abs(budget) / gmax)
    if helix is not None:
        (cx, cy), side = helix
        radius = HELIX_RADIUS * prm.turn_radius
        rho = math.hypot(x - cx, y - cy)
        chi_d = wrap_angle(
            math.atan2(y - cy, x - cx)
            + side * (math.pi / 2 + math.atan(2.0 * (rho - radius) / radius))
        )
        ff_chi = side * prm.speed / radius
        gamma_d, ff_gamma = math.copysign(gmax, budget), 0.0
    elif demand is None or math.isnan(demand[0]):
        chi_d, gamma_d, ff_chi, ff_gamma = phi3, 0.0, 0.0, 0.0
    else:
        chi_d, gamma, course_curvature, gamma_curvature = demand
        ff_chi = prm.speed * course_curvature
        turn = _long_way(law, p, phi3, wrap_angle(chi_d - phi3))
        if turn is not None:
            chi_d, ff_chi = wrap_angle(phi3 + turn * TURN_CHECK), 0.0
        if abs(budget) >= ALTITUDE_BUDGET * gmax:
            gamma_d, ff_gamma = math.copysign(gmax, budget), 0.0
        else:
            gamma_d = clamp(gamma, -gmax, gmax)
            ff_gamma = prm.speed * gamma_curvature if abs(gamma) < gmax else 0.0
    omega3 = clamp(ff_chi + k_rate * wrap_angle(chi_d - phi3), -cap, cap)
    omega2 = clamp(ff_gamma + k_rate * wrap_angle(gamma_d - phi2), -cap, cap)
    omega2 = clamp(omega2, (-gmax - phi2) * k_rate, (gmax - phi2) * k_rate)
    logged = nf.scalar_gradient()(x, y, z)  # the logged V and grad V: the paper law's
    return Command(prm.speed, law.k_phi1 * wrap_angle(-phi1), omega2, omega3, 0.0, gamma_d,
                   chi_d, *logged, along, prm.speed, 0.0)  # fmt: skip


def _states(law: FixedWingLaw, rng: np.random.Generator, n: int) -> list[tuple]:
    """States over the workspace: uniform in the ball, and 1e-7..10 units from the obstacles'
    surfaces (either side), the boundary, the target and the gate; any attitude."""
    nf, ws = law.nf, law.nf.workspace

    def around(centre, radius, count, side=1.0):
        u = rng.normal(size=(count, 3))
        u /= np.linalg.norm(u, axis=1)[:, None]
        return np.asarray(centre) + u * (radius + side * 10.0 ** rng.uniform(-7, 1, (count, 1)))

    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    reach = [o.radius + ws.vehicle_radius for o in ws.obstacles]
    points = np.vstack([
        u * ws.radius * rng.uniform(size=(n, 1)) ** (1 / 3),
        *(around(o.center_ned, r, n // 10) for o, r in zip(ws.obstacles, reach, strict=True)),
        *(around(o.center_ned, r, n // 40, -1.0)
          for o, r in zip(ws.obstacles, reach, strict=True)),
        around((0.0, 0.0, 0.0), math.sqrt(ws.radius**2 - ws.vehicle_radius**2), n // 10, -1.0),
        around(nf.target_ned, 0.0, n // 10),
        around(law.gate_nf.target_ned, 0.0, n // 10),
    ])  # fmt: skip
    attitude = rng.uniform([-1.0, -0.5, -4.0], [1.0, 0.5, 4.0], (len(points), 3))
    return [tuple(float(v) for v in s) for s in np.hstack([points, attitude])]


def _assert_same(law: FixedWingLaw, states: list[tuple]) -> None:
    """Each state from a law that flies no helix and holds no turn or guard yet (its
    state)."""

    def fresh(n):
        law.helix = law.turn = None
        law.guarded = False
        return law(n)

    got = np.array([fresh(n) for n in states])
    ref = np.array([reference_command(law, n) for n in states])
    np.testing.assert_allclose(got, ref, rtol=RTOL, atol=ATOL)


@pytest.fixture(scope="module")
def c172p():
    profile = load_profile("c172p")
    return profile, vehicle_limits(profile, profile.metres_per_unit)


@pytest.mark.parametrize("vehicle", ["c172p", "f16", "kinematic"])
def test_the_same_commands_as_the_vectorised_law_on_random_states(vehicle):
    """paper.toml (3 obstacles) and a random field behind the target."""
    limits = None
    if vehicle != "kinematic":
        profile = load_profile(vehicle)
        limits = vehicle_limits(profile, profile.metres_per_unit)
    batch = load_batch(ROOT / "scenarios" / "batch" / "flyable-c172p.toml")
    fields = generate(dataclasses.replace(batch.generator, count=1), 7, "prop", "batch")
    rng = np.random.default_rng(2026)
    for scenario in (nav.load_scenario(ROOT / "scenarios" / "paper.toml"), *fields):
        law = make_law("dnf-fixedwing", scenario, limits)
        _assert_same(law, _states(law, rng, 200))


def test_the_same_commands_along_a_flight(c172p):
    """Every guidance sample of the envelope rung's c172p on c172p-approach.toml."""
    profile, limits = c172p
    scenario = nav.load_scenario(ROOT / "scenarios" / "c172p-approach.toml")
    law = make_law("dnf-fixedwing", scenario, limits)
    states: list[tuple] = []

    def recorded(n):
        states.append(tuple(float(v) for v in n))
        return law(n)

    assert fly_envelope(Setup.of(scenario, profile), recorded).status == "arrived"
    assert len(states) > 1000
    _assert_same(law, states)
