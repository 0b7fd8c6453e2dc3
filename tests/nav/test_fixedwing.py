"""dnf-fixedwing (nav.fixedwing): its demands stay within the envelope and pass the guidance
adapter unclipped, its feed-forward is the field line's curvature, it keeps clear of the
obstacles on random fields, and on JSBSim's c172p it arrives aligned where the paper's law
only captures."""

import dataclasses
import math

import numpy as np
import pytest

import nav
from dnfsim.batch.file import load_batch
from dnfsim.batch.generator import generate
from dnfsim.models.envelope import fly_envelope
from fdm_bridge import load_profile
from fdm_bridge.flight import fly
from fdm_bridge.guidance import AirState, Guidance
from fdm_bridge.setup import Setup, guidance_settings, limits_of, vehicle_limits
from nav.fixedwing import (
    GATE_TURN_RADII,
    PROPORTIONAL_REGION,
    field_demand,
    fixedwing_law,
    gate_distance,
)
from nav.law import BUILTIN, VehicleLimits, make_law
from tests.conftest import ROOT

pytestmark = pytest.mark.jsbsim  # flies JSBSim (`make test-fast` leaves it out)

BATCH = ROOT / "scenarios" / "batch" / "flyable-c172p.toml"
PROFILES = ("c172p", "J3Cub", "t6texan2", "f16")


@pytest.fixture(scope="module")
def batch():
    return load_batch(BATCH)


def _fields(batch, seed: int, count: int) -> list[nav.Scenario]:
    spec = dataclasses.replace(batch.generator, count=count)
    return generate(spec, seed, "prop", str(BATCH))


def _random_states(scenario: nav.Scenario, rng: np.random.Generator, n: int) -> list[tuple]:
    """Random states in free space: position, bank, elevation within +-30 deg, azimuth."""
    ws = scenario.workspace
    out = []
    while len(out) < n:
        p = rng.uniform(-140.0, 140.0, 3)
        if np.linalg.norm(p) >= ws.radius - ws.vehicle_radius:
            continue
        if any(np.linalg.norm(p - np.asarray(o.center_ned)) <= o.radius + ws.vehicle_radius
               for o in ws.obstacles):  # fmt: skip
            continue
        bank, gamma, course = rng.uniform(-1, 1), rng.uniform(-0.5, 0.5), rng.uniform(-4, 4)
        out.append((*p, bank, gamma, course))
    return out


def test_registered_as_a_builtin():
    assert BUILTIN["dnf-fixedwing"] is fixedwing_law


@pytest.mark.parametrize("name", PROFILES)
def test_demands_within_the_envelope_on_random_states(batch, name):
    """Cruise speed, forward, the course rate within the cap, gamma_d within the symmetric
    climb/descent limit, and omega2 never carrying the elevation past it."""
    profile = load_profile(name)
    vehicle = vehicle_limits(profile, profile.metres_per_unit)
    gmax = min(vehicle.max_climb, vehicle.max_descent)
    rng = np.random.default_rng(15)
    for scenario in _fields(batch, 7, 3):
        law = make_law("dnf-fixedwing", scenario, vehicle)
        for n in _random_states(scenario, rng, 60):
            cmd = law(n)
            assert cmd.u == pytest.approx(vehicle.cruise_speed) and cmd.backwards == 0.0
            assert abs(cmd.omega3) <= vehicle.max_turn_rate + 1e-12
            assert abs(cmd.phi2_d) <= gmax + 1e-12
            k = vehicle.max_turn_rate / PROPORTIONAL_REGION
            assert (gmax - n[4]) * k + 1e-12 >= cmd.omega2 >= (-gmax - n[4]) * k - 1e-12
            assert all(math.isfinite(v) for v in cmd[:7])


def test_the_adapter_flies_the_commands_unclipped(batch):
    """At cruise, wings level, on course: the adapter neither clips the speed nor reverses
    nor flips to the front side, and gamma_d is inside its own limits."""
    profile = load_profile("c172p")
    mpu = profile.metres_per_unit
    vehicle = vehicle_limits(profile, mpu)
    scenario = _fields(batch, 7, 1)[0]
    law = make_law("dnf-fixedwing", scenario, vehicle)
    cruise = limits_of(profile).cruise_airspeed_mps
    rng = np.random.default_rng(3)
    for n in _random_states(scenario, rng, 40):
        cmd = law(n)
        guidance = Guidance(guidance_settings(Setup.of(scenario, profile), 0.05), cruise)
        air = AirState(cmd.phi3_d, cmd.phi3_d, n[4], 0.0, cruise, 1.0, cruise, 1000.0)
        ref = guidance(cmd, air)
        assert not (ref.speed_clipped or ref.reversing or ref.front_side or ref.gamma_clipped)
        assert ref.airspeed_mps == pytest.approx(cruise)
        assert ref.gamma_rad == cmd.phi2_d


def test_feed_forward_is_the_curvature_of_the_field_line(batch):
    """d chi / ds and d gamma / ds from the Hessian equal the change of the field's course
    and elevation one small step along the field."""
    scenario = _fields(batch, 11, 1)[0]
    nf = nav.DipolarNavigationFunction.from_scenario(scenario)
    rng = np.random.default_rng(5)
    ds = 1e-4
    for n in _random_states(scenario, rng, 30):
        p = np.array(n[:3])
        here = field_demand(nf, p)
        ahead = field_demand(nf, p + ds * here.direction)
        behind = field_demand(nf, p - ds * here.direction)
        dchi = math.remainder(ahead.course - behind.course, math.tau) / (2 * ds)
        dgamma = (ahead.gamma - behind.gamma) / (2 * ds)
        assert here.course_curvature == pytest.approx(dchi, rel=1e-4, abs=1e-8)
        assert here.gamma_curvature == pytest.approx(dgamma, rel=1e-4, abs=1e-8)


def test_gate_shortened_by_an_obstacle_on_the_axis():
    ws = nav.Workspace(150.0, 2.0, (nav.Obstacle((-20.0, 3.0, 0.0), 5.0),))
    nf = nav.DipolarNavigationFunction(ws, (0.0, 0.0, 0.0), 0.0, 4.0, 1e-6)
    d = gate_distance(nf, 30.0)
    assert d == pytest.approx(20.0 - math.sqrt(9.0**2 - 3.0**2))
    free = dataclasses.replace(nf, workspace=nav.Workspace(150.0, 2.0))
    assert gate_distance(free, 30.0) == 30.0


def test_clear_of_obstacles_on_random_fields_envelope_rung(batch):
    """Collision avoidance as a measured property: on random fields behind the target the
    envelope rung of the c172p never touches an obstacle or the boundary (over 120 s of
    flight each, arrived or not)."""
    profile = load_profile("c172p")
    vehicle = vehicle_limits(profile, profile.metres_per_unit)
    for field in _fields(batch, 2027, 3):
        scenario = nav.with_settings(field, ["flight.duration=120"])
        result = fly_envelope(
            Setup.of(scenario, profile), make_law("dnf-fixedwing", scenario, vehicle)
        )
        assert result.status != "collision", result.detail
        clear = result.summary()["min_clearance"]
        assert clear["boundary"] > 0.0
        assert clear["obstacles"] is None or min(clear["obstacles"]) > 0.0


def test_gate_is_set_by_the_turn_radius():
    profile = load_profile("c172p")
    vehicle = vehicle_limits(profile, profile.metres_per_unit)
    nf = nav.DipolarNavigationFunction(nav.Workspace(150.0, 2.0), (0.0, 0.0, 0.0), 0.0, 4.0, 1e-6)
    law = fixedwing_law(nav.load_scenario(ROOT / "scenarios" / "paper.toml"), vehicle)
    assert gate_distance(nf, GATE_TURN_RADII * vehicle.min_turn_radius) == pytest.approx(
        GATE_TURN_RADII * vehicle.min_turn_radius
    )
    assert law.params.speed == vehicle.cruise_speed


def test_c172p_arrives_aligned_where_the_paper_law_only_captures(batch):
    """Field 0 of flyable-c172p on JSBSim's c172p: the paper's law enters the capture sphere
    misaligned, dnf-fixedwing enters it aligned in heading and flight-path angle."""
    profile = load_profile("c172p")
    vehicle = vehicle_limits(profile, profile.metres_per_unit)
    scenario = _fields(batch, batch.seed, 1)[0]
    paper = fly(scenario, profile, law=make_law("dnf", scenario, vehicle))
    assert paper.status == "captured", paper.detail
    result = fly(scenario, profile, law=make_law("dnf-fixedwing", scenario, vehicle))
    assert result.status == "arrived", result.detail
    capture = result.summary()["capture"]
    assert abs(capture["heading_error_deg"]) <= 15.0 and abs(capture["gamma_error_deg"]) <= 5.0


# --- the law's parts against closed forms (paper.toml: target at the origin, axis north) ----

LIMITS = VehicleLimits(floor_speed=1.2, cruise_speed=1.5, max_turn_rate=0.3,
                       min_turn_radius=5.0, max_climb=0.087, max_descent=0.12)  # fmt: skip


@pytest.fixture(scope="module")
def paper_law():
    return fixedwing_law(nav.load_scenario(ROOT / "scenarios" / "paper.toml"), LIMITS)


def test_the_gate_and_the_final_region(paper_law):
    d = paper_law.params.gate_distance
    assert d == pytest.approx(3.5 * 5.0)  # no obstacle on the axis of paper.toml
    assert paper_law.gate_nf.target_ned == pytest.approx((-d, 0.0, 0.0))
    at = paper_law.field_for
    assert at(np.array([-d / 2, 0.0, 0.0])) is paper_law.nf
    assert at(np.array([-d, 0.5 * d, 0.0])) is paper_law.nf  # the cone's edges belong to it
    assert at(np.array([0.0, 0.0, 0.5 * d])) is paper_law.nf
    for outside in ([-d - 0.01, 0.0, 0.0], [0.01, 0.0, 0.0], [-d / 2, 0.0, 0.5 * d + 0.01]):
        assert at(np.array(outside)) is paper_law.gate_nf, outside


def test_the_altitude_budget_closes_the_height_over_the_path_left(paper_law):
    d = paper_law.params.gate_distance
    p = (-10.0, 3.0, 5.0)  # 5 units below the target (at the origin)
    budget = paper_law._altitude_budget
    assert budget(*p, False) == pytest.approx(math.atan2(5.0, math.hypot(10, 3)))
    via_gate = math.hypot(-10.0 + d, 3.0) + d
    assert budget(*p, True) == pytest.approx(math.atan2(5.0, via_gate))
    assert budget(-10.0, 3.0, -5.0, True) == pytest.approx(-math.atan2(5.0, via_gate))


def test_the_column_to_the_targets_altitude_clears_obstacles_by_a_turn_radius(paper_law):
    """Obstacle 0 of paper.toml: centre (-60, 60, 20), radius 15, vehicle radius 2: reach 22."""
    clear = paper_law._column_clear
    assert not clear(-60.0, 60.0 + 21.9, 20.0) and clear(-60.0, 60.0 + 22.1, 20.0)
    # from above (z < 0): the column down to z = 0 passes 20 units above the centre
    assert not clear(-60.0, 60.0, -30.0)  # 20 < 22
    assert clear(-60.0, 70.0, -30.0)  # 10^2 + 20^2 = 500 > 22^2


def _command(law, n):
    cmd = law(n)
    return cmd, cmd[5], cmd[6]  # the command, gamma_d, chi_d


def test_the_command_flies_the_envelope_and_the_budget(paper_law):
    gmax, cap = 0.087, 0.3
    # 40 units below the target, far behind the gate: the budget asks for the whole climb
    cmd, gamma_d, _ = _command(paper_law, (-60.0, -20.0, 40.0, 0.3, 0.0, 0.0))
    assert gamma_d == gmax and cmd.u == 1.5 and cmd.u_raw == 1.5 and cmd.backwards == 0.0
    assert cmd.omega1 == pytest.approx(-0.3)  # wings level: k_phi1 wrap(-phi1), k_phi1 = 1
    assert cmd.x_along == pytest.approx(-60.0)
    # at the limit already: no rate that would carry the elevation past it
    cmd, _, _ = _command(paper_law, (-60.0, -20.0, 40.0, 0.0, gmax, 0.0))
    assert cmd.omega2 <= 0.0
    # 40 units above: the whole descent the symmetric limit allows
    _, gamma_d, _ = _command(paper_law, (-60.0, -20.0, -40.0, 0.0, 0.0, 0.0))
    assert gamma_d == -gmax
    # a course error of 180 deg: the rate cap
    cmd, _, chi_d = _command(paper_law, (-60.0, -20.0, 0.0, 0.0, 0.0, math.pi))
    assert abs(cmd.omega3) == pytest.approx(cap)


def test_the_course_is_the_fields_at_the_targets_altitude_where_the_column_is_clear(paper_law):
    p = (-100.0, -50.0, 3.0)
    assert paper_law._column_clear(*p)
    assert paper_law.field_for(np.array(p)) is paper_law.open_gate_nf  # far: no guard
    level = field_demand(paper_law.open_gate_nf, np.array([p[0], p[1], 0.0]))
    own = field_demand(paper_law.open_gate_nf, np.array(p))
    _, gamma_d, chi_d = _command(paper_law, (*p, 0.0, 0.0, 0.0))
    assert chi_d == level.course and chi_d != own.course
    assert gamma_d == pytest.approx(max(-0.087, min(0.087, own.gamma)))  # 3 units: no budget
    blocked = (-60.0, 60.0 + 21.0, 20.0)  # beside obstacle 0: its own course
    assert not paper_law._column_clear(*blocked)
    _, _, chi_d = _command(paper_law, (*blocked, 0.0, 0.0, 0.0))
    assert chi_d == field_demand(paper_law.field_for(np.array(blocked)), np.array(blocked)).course
