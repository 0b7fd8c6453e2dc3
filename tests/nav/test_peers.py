"""The peer baselines (nav.peers): L1's lateral acceleration on a circle, the vector field's
convergence to a line and an orbit, the potential field's gradient and force direction,
the planner's path clear of the inflated obstacles (and deterministic, in NED), every
peer's command within the vehicle's limits, and each peer flown on the kinematic model."""

import math
import sys

import numpy as np
import pytest

import nav
from fdm_bridge import load_profile
from fdm_bridge.setup import vehicle_limits
from nav.kinematics import propagate
from nav.law import BUILTIN, LawError, make_law
from nav.peers.apf import PotentialField, default_params
from nav.peers.common import Finisher, Flight, flight_of
from nav.peers.follow import FieldGains, L1Law, VectorFieldLaw, default_path, l1_acceleration
from nav.peers.path import Path, Segment
from nav.peers.planned import PlannerParams, plan
from tests.conftest import SCENARIOS

PEERS = ("l1", "vector-field", "potential-field", "planned")


@pytest.fixture(scope="module")
def approach() -> nav.Scenario:
    return nav.load_scenario(SCENARIOS / "c172p-approach.toml")


@pytest.fixture(scope="module")
def c172p():
    profile = load_profile("c172p")
    return vehicle_limits(profile, profile.metres_per_unit)


def _circle(radius: float, direction: float) -> Path:
    """A circle of ``radius`` through the origin on course 0 (``direction`` +1: right)."""
    return Path((Segment((0.0, 0.0), 0.0, 50 * math.tau * radius, direction / radius),),
                (0.0,), (0.0,))  # fmt: skip


def _line() -> Path:
    return Path((Segment((0.0, 0.0), 0.0, 1e5),), (0.0,), (0.0,))


FAST = Flight(speed=1.5, max_turn_rate=10.0, turn_radius=0.15, max_climb=0.1, max_descent=0.1)
"""A vehicle whose cap never binds (the closed forms are the unsaturated laws')."""


def test_registered_as_builtins():
    assert all(name in BUILTIN for name in PEERS)


@pytest.mark.parametrize("radius, l1", [(10.0, 5.0), (10.0, 12.0), (30.0, 9.0)])
@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_l1_lateral_acceleration_on_a_circle_is_v2_over_r(approach, radius, l1, direction):
    """On the circle, course on its tangent, the reference point L1 ahead along the chord
    makes sin(eta) = L1 / (2 R), and a = 2 V^2 sin(eta) / L1 = V^2 / R."""
    assert l1_acceleration(2.0, l1, math.asin(l1 / (2 * radius))) == pytest.approx(4.0 / radius)
    law = L1Law(_circle(radius, direction), FAST, Finisher(approach, FAST), l1)
    path = law.path
    for s in (0.0, 3.0, 17.0):
        law._s = s  # the vehicle at s on the circle, on its tangent
        x, y, z = path.point(s)
        cmd = law((x, y, z, 0.0, 0.0, path.course(s)))
        assert cmd.omega3 * FAST.speed == pytest.approx(
            direction * FAST.speed**2 / radius, rel=1e-6
        )
        assert cmd.phi3_d == pytest.approx(math.remainder(path.course(s), math.tau), abs=1e-6)


def _fly(law, n, seconds: float, rate_hz: float = 50.0):
    """The kinematic model of eq. (2) under ``law`` (its states)."""
    h = 1.0 / rate_hz
    states = [n]
    for _ in range(int(seconds * rate_hz)):
        cmd = law(n)
        n = propagate(n, cmd.u, (cmd.omega1, cmd.omega2, cmd.omega3), h)
        states.append(n)
    return np.array(states)


@pytest.mark.parametrize("offset", [-30.0, -3.0, 4.0, 40.0])
def test_vector_field_converges_to_a_line(approach, offset):
    """From beside the line on a parallel course: the cross-track error decays
    monotonically and ends below 1e-3 units."""
    fl = flight_of(None)
    law = VectorFieldLaw(_line(), fl, Finisher(approach, fl), FieldGains(math.radians(60), 0.1, 2))
    states = _fly(law, (0.0, offset, 0.0, 0.0, 0.0, 0.0), 240.0)
    e = np.abs(states[:, 1])
    assert np.all(np.diff(e) <= 1e-12)
    assert e[-1] < 1e-3


@pytest.mark.parametrize("start_distance", [3.0, 25.0])
@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_vector_field_converges_to_an_orbit(approach, start_distance, direction):
    """From inside and outside an orbit of radius 12 (centre to the right or the left): the
    distance to the centre converges to the radius, on the orbit's direction."""
    fl = flight_of(None)
    rho = 12.0
    path = _circle(rho, direction)
    cx, cy = path.segments[0].center
    law = VectorFieldLaw(path, fl, Finisher(approach, fl), FieldGains(math.radians(60), 0.1, 2))
    start = (cx - start_distance, cy, 0.0, 0.0, 0.0, 0.0)
    states = _fly(law, start, 400.0)
    d = np.hypot(states[:, 0] - cx, states[:, 1] - cy)
    assert abs(d[-1] - rho) < 1e-2
    assert np.all(np.abs(d[-2000:] - rho) < 0.1)
    bearing = np.unwrap(np.arctan2(states[:, 1] - cy, states[:, 0] - cx))
    assert np.sign(bearing[-1] - bearing[-2000]) == direction  # clockwise from above: +1


def test_potential_field_gradient_matches_finite_differences(approach):
    field = PotentialField(approach, default_params(flight_of(None)))
    rng = np.random.default_rng(3)
    checked = 0
    while checked < 200:
        p = rng.uniform(-140, 140, 3)
        obs, bound = approach.workspace.clearances(p[None])
        if obs.min() <= 0.5 or bound[0] <= 0.5:
            continue
        _, grad = field.value_and_gradient(p)
        h = 1e-5
        fd = [(field.value_and_gradient(p + h * e)[0] - field.value_and_gradient(p - h * e)[0])
              / (2 * h) for e in np.eye(3)]  # fmt: skip
        assert grad == pytest.approx(fd, rel=1e-5, abs=1e-6)
        checked += 1


def test_potential_field_force_direction(approach):
    """Far from every surface the force points at the target; within an obstacle's
    influence it adds a push straight away from the obstacle's centre."""
    prm = default_params(flight_of(None))
    field = PotentialField(approach, prm)
    p = np.array([-100.0, -60.0, 0.0])  # > rho0 from every surface
    _, grad = field.value_and_gradient(p)
    to_target = -p / np.linalg.norm(p)
    assert -grad / np.linalg.norm(grad) == pytest.approx(to_target, abs=1e-12)
    ob = approach.workspace.obstacles[0]
    c = np.asarray(ob.center_ned)
    p = c + np.array([0.0, 1.0, 0.0]) * (ob.radius + approach.workspace.vehicle_radius + 4.0)
    _, grad = field.value_and_gradient(p)
    rel = p - approach.target_ned
    attraction = prm.d_star * prm.zeta * rel / np.linalg.norm(rel)
    push = -(grad - attraction)
    assert np.cross(push, p - c) == pytest.approx(np.zeros(3), abs=1e-9)
    assert push @ (p - c) > 0.0


def _random_states(scenario, rng, count):
    ws = scenario.workspace
    out = []
    while len(out) < count:
        p = rng.uniform(-140.0, 140.0, 3)
        obs, bound = ws.clearances(p[None])
        if obs.min() <= 0.0 or bound[0] <= 0.0:
            continue
        out.append((*p, rng.uniform(-1, 1), rng.uniform(-0.5, 0.5), rng.uniform(-4, 4)))
    return out


@pytest.mark.parametrize("name", PEERS)
def test_commands_finite_and_within_the_vehicle_limits(approach, c172p, name):
    law = make_law(name, approach, c172p)
    for n in _random_states(approach, np.random.default_rng(7), 300):
        cmd = law(n)
        assert all(math.isfinite(v) for v in cmd[:7])
        assert cmd.u == c172p.cruise_speed
        assert abs(cmd.omega3) <= c172p.max_turn_rate + 1e-12
        assert abs(cmd.omega2) <= c172p.max_turn_rate + 1e-12
        assert -c172p.max_descent - 1e-12 <= cmd.phi2_d <= c172p.max_climb + 1e-12
        assert cmd.backwards == 0.0


def test_default_path_is_continuous_and_ends_on_the_approach_line(approach):
    fl = flight_of(None)
    path = default_path(approach, fl)
    s = 0.0
    for a, b in zip(path.segments[:-1], path.segments[1:], strict=True):
        s += a.length
        assert a.point(a.length) == pytest.approx(b.start, abs=1e-9)
        assert math.remainder(a.course_at(a.length) - b.course, math.tau) == pytest.approx(
            0, abs=1e-9
        )
    # the target on the line, on the target's azimuth, at its altitude
    s_t = path.nearest(approach.target_ned, 0.0, path.length)
    assert path.point(s_t) == pytest.approx(approach.target_ned, abs=1e-9)
    assert math.remainder(path.course(s_t) - approach.target_azimuth, math.tau) == pytest.approx(0)


def _blocked(approach) -> nav.Scenario:
    """c172p-approach with one obstacle across the obstacle-free optimum, the start 6 up."""
    return approach.with_overrides(
        obstacles=[{"center": [-75.0, 20.0, 0.0], "radius": 8.0}],
        start={"position": [-120.0, 40.0, -6.0]},
    )


@pytest.fixture(scope="module")
def blocked_plan(approach):
    scenario = _blocked(approach)
    return scenario, plan(scenario, flight_of(None), PlannerParams(iterations=300))


def test_planned_path_clear_of_the_inflated_obstacles(blocked_plan):
    """Every interpolated state keeps the inflation (the turn radius and the margin) from
    every obstacle surface and the boundary, to within the sagitta of the checked chords."""
    scenario, p = blocked_plan
    obs, bound = scenario.workspace.clearances(p.poses[:, :3])
    assert p.inflation == pytest.approx(1.25 * flight_of(None).turn_radius)
    assert obs.min() >= p.inflation - 1e-2
    assert bound.min() >= p.inflation - 1e-2
    assert p.optimum <= p.length <= p.raw_length


def test_planned_path_in_ned(blocked_plan):
    """OMPL's z up and yaw map onto NED's z down and course: the path starts at the start
    pose (6 units up) and ends at the target, and it moves along its course."""
    scenario, p = blocked_plan
    assert p.poses[0] == pytest.approx([*scenario.start_ned, scenario.start_attitude[2]])
    assert p.poses[-1] == pytest.approx([*scenario.target_ned, scenario.target_azimuth])
    step = np.diff(p.poses[:-1, :2], axis=0)
    motion = np.arctan2(step[:, 1], step[:, 0])
    turn = np.abs(np.remainder(motion - p.poses[:-2, 3] + np.pi, 2 * np.pi) - np.pi)
    assert turn.max() < 0.2  # one interpolation step of R / 8 turns by 1/16 rad on an arc


def test_planner_keeps_the_thickest_inflation_that_has_a_path(approach):
    """An inflation that leaves the start inside an obstacle has no path: the next, thinner
    one of the schedule is tried and kept, with its own clearance and budget."""
    scenario = _blocked(approach)
    fl = flight_of(None)
    params = PlannerParams(inflation_turn_radii=(6.0, 1.25), iterations=300, last_iterations=150)
    p = plan(scenario, fl, params)
    assert (p.tries, p.iterations) == (2, 150)
    assert p.inflation == pytest.approx(1.25 * fl.turn_radius)
    obs, _ = scenario.workspace.clearances(p.poses[:, :3])
    assert obs.min() >= p.inflation - 1e-2


def test_planner_with_no_inflation_left_names_the_thinnest(approach):
    fl = flight_of(None)
    with pytest.raises(LawError, match=r"the start is within 51.6 units \(the thinnest"):
        plan(_blocked(approach), fl, PlannerParams(inflation_turn_radii=(8.0, 6.0)))


def test_planner_is_deterministic_for_a_fixed_seed(approach):
    scenario = _blocked(approach)
    fl = flight_of(None)
    first = plan(scenario, fl, PlannerParams(iterations=150, seed=1))
    plan(scenario, fl, PlannerParams(iterations=150, seed=2))  # another plan in between
    again = plan(scenario, fl, PlannerParams(iterations=150, seed=1))
    assert np.array_equal(first.poses, again.poses)
    assert (first.length, first.raw_length) == (again.length, again.raw_length)


def test_planned_without_ompl_is_a_one_line_law_error(approach, monkeypatch):
    monkeypatch.setitem(sys.modules, "ompl", None)  # as if not installed
    with pytest.raises(LawError, match=r"pip install 'dnfsim\[planner\]'"):
        make_law("planned", approach)


@pytest.mark.parametrize("name", PEERS)
def test_each_peer_arrives_on_the_kinematic_model(approach, c172p, name):
    """c172p-approach with the c172p's limits (the shipped scenario, the only one tuned on)."""
    result = nav.simulate(approach, law=make_law(name, approach, c172p))
    assert result.status == "arrived", result.detail
    assert result.law_name == name


def test_planned_start_course_wrapped_into_ompl_yaw(paper):
    """paper.toml starts on an azimuth of -270 deg, outside OMPL's yaw bounds: wrapped, the
    plan starts on it and reaches the target."""
    p = plan(paper, flight_of(None), PlannerParams(iterations=150))
    assert p.poses[0, 3] == pytest.approx(math.remainder(paper.start_attitude[2], math.tau))
    assert p.poses[-1, :3] == pytest.approx(paper.target_ned)
