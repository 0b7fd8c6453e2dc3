"""Every status of every model, each reached by a real run built to reach it.

Models and the statuses they can end in: the kinematic twin (:func:`nav.simulate`: arrived,
captured, collision, diverged, timeout), the point-mass rungs of the ladder (envelope and
reduced: arrived, captured, collision, ground, timeout) and the JSBSim flight
(:func:`fdm_bridge.flight.fly`: all of :data:`FLIGHT_STATUSES`). A failure status is
asserted with the sample it happened at: the last one, and the first to cross the limit
(a check that fires late, early or never fails the test). The tolerances of the finish
line are derived from the run itself (half and twice the error at the capture), so that
``arrived`` and ``captured`` are both reached on one and the same path.

Each JSBSim flight starts near its event and lasts seconds (tens of milliseconds of CPU).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import nav
from dnfsim.models.envelope import fly_envelope
from dnfsim.models.reduced import fly_reduced
from fdm_bridge import load_profile
from fdm_bridge.flight import fly
from fdm_bridge.flight_result import FLIGHT_STATUSES
from fdm_bridge.setup import Setup, vehicle_limits
from nav.law import make_law
from nav.result import STATUSES
from tests.conftest import SCENARIOS, shared
from tests.dnfsim.models.test_energy import PARAMS as ENERGY_PARAMS

pytestmark = pytest.mark.jsbsim  # flies JSBSim (`make test-fast` leaves it out)

NAN = math.nan


@pytest.fixture(scope=shared)
def c172p():
    return load_profile("c172p")


@pytest.fixture(scope=shared)
def near(c172p) -> nav.Scenario:
    """25 units behind the target, 2 units to the side and 1 below, no obstacles: arrives
    in ~15 s, climbing."""
    s = nav.load_scenario(SCENARIOS / "c172p-approach.toml")
    return s.with_overrides(obstacles=[], start={"position": [-25.0, 2.0, 1.0]},
                            flight={"duration": 40.0})  # fmt: skip


def straight(speed: float):
    """A law that holds its course and elevation at ``speed`` (units/s): no turn at all."""

    def law(n):
        return nav.Command(speed, 0.0, 0.0, 0.0, 0.0, n[4], n[5], NAN, NAN, NAN, NAN, NAN,
                           speed, 0.0)  # fmt: skip

    return law


def nan_law(n):
    """A law whose every output is NaN (a numerical breakdown)."""
    return nav.Command(*([NAN] * len(nav.Command._fields)))


def assert_first_contact_is_the_end(result) -> None:
    """The run's last sample is the first whose chord clearance (obstacles or boundary,
    recomputed from the positions) is <= 0: the collision was neither missed nor early."""
    clear = np.minimum(result.clearance_obstacles.min(axis=1, initial=np.inf),
                       result.clearance_boundary)  # fmt: skip
    contact = np.flatnonzero(clear <= 0.0)
    assert contact.size, "no sample touches anything"
    assert contact[0] == len(result.t) - 1


def assert_first_crossing_is_the_end(values: np.ndarray, outside) -> None:
    """``outside(values)`` holds at the last sample and at no earlier one."""
    bad = np.flatnonzero(outside(np.asarray(values, dtype=float)))
    assert bad.size and bad[0] == len(values) - 1, bad[:3]


def capture_errors(result) -> tuple[float, float]:
    """|heading error| and |gamma| (deg) at the first sample inside the capture sphere."""
    cap = result.summary()["capture"]
    return abs(cap["heading_error_deg"]), abs(cap["gamma_error_deg"])


def assert_the_alignment_decides(first, scenario, fly_with, whole: bool = False) -> None:
    """``first`` flown again with the heading and gamma tolerances at twice and half its
    capture errors: arrived only when both are inside, and the same path every time (the
    whole path where ``whole``, else up to ``first``'s end)."""
    assert first.status in ("arrived", "captured")
    heading, gamma = capture_errors(first)
    assert heading > 0.1 and gamma > 0.01
    for h_scale, g_scale, status in [(2, 2, "arrived"), (0.5, 2, "captured"),
                                     (2, 0.5, "captured")]:  # fmt: skip
        s = scenario.with_overrides(flight={"heading_tolerance_deg": heading * h_scale,
                                            "gamma_tolerance_deg": gamma * g_scale})  # fmt: skip
        r = fly_with(s)
        assert r.status == status, (h_scale, g_scale)
        assert np.array_equal(r.p_ned_m if whole else r.p_ned_m[: len(first.t)], first.p_ned_m)


def test_every_model_reaches_every_status_of_the_registry():
    """The registry's statuses of each model are the ones this module reaches: the
    kinematic model's (arrived ... timeout, without an aircraft's failures), the point
    masses' (plus ground) and JSBSim's (all of them)."""
    from dnfsim.models import REGISTRY

    assert REGISTRY["kinematic"].statuses == STATUSES
    for rung in RUNGS:
        assert set(REGISTRY[rung].statuses) == {*STATUSES, "ground"}
    assert set(REGISTRY["jsbsim"].statuses) == set(FLIGHT_STATUSES)


def test_every_status_is_listed_once():
    assert sorted(STATUSES) == sorted({"arrived", "captured", "collision", "boundary",
                                       "timeout", "diverged"})  # fmt: skip
    assert sorted(FLIGHT_STATUSES) == sorted({*STATUSES, "ground", "stall", "upset"})


# --- the kinematic twin ---------------------------------------------------------------------


@pytest.fixture(scope=shared)
def kinematic_errors(paper_result) -> tuple[float, float]:
    assert paper_result.summary()["capture"] is not None
    heading, gamma = capture_errors(paper_result)
    assert heading > 1.0 and gamma > 0.1  # both tolerances can be set on either side
    return heading, gamma


@pytest.mark.parametrize(
    "heading_scale, gamma_scale, status",
    [(2.0, 2.0, "arrived"), (0.5, 2.0, "captured"), (2.0, 0.5, "captured")],
    ids=["aligned", "heading-off", "gamma-off"],
)
def test_kinematic_arrived_or_captured_by_the_alignment_at_capture(
    paper, paper_result, kinematic_errors, heading_scale, gamma_scale, status
):
    """The same path judged by tolerances on either side of its capture errors: aligned
    needs both within (a heading or a gamma out of tolerance alone is ``captured``)."""
    heading, gamma = kinematic_errors
    s = paper.with_overrides(flight={"heading_tolerance_deg": heading * heading_scale,
                                     "gamma_tolerance_deg": gamma * gamma_scale})  # fmt: skip
    r = nav.simulate(s)
    assert r.status == status
    assert np.array_equal(r.state, paper_result.state)  # the status does not change the path


def test_kinematic_collision_with_an_obstacle(paper):
    """Pure pursuit flies at the target through the obstacles the law would avoid."""
    r = nav.simulate(paper.with_overrides(control={"law": "pure-pursuit"}))
    assert (r.status, r.detail) == ("collision", "obstacles[1]")
    assert_first_contact_is_the_end(r)
    assert r.clearance_obstacles[-1, 1] <= 0.0 < r.clearance_boundary[-1]


def test_kinematic_collision_on_a_chord_between_samples(paper):
    """A 0.1-unit obstacle centred between two samples 0.4 units apart: both samples are
    clear of it, the step between them is not."""
    step = paper.control.u_max / paper.control.rate_hz  # 0.4 units a step
    s = paper.with_overrides(
        workspace={"vehicle_radius": 0.05},
        obstacles=[{"center": [-10.0 + 10.5 * step, 0.0, 0.0], "radius": 0.05}],
        start={"position": [-10.0, 0.0, 0.0], "attitude_deg": [0.0, 0.0, 0.0]},
        control={"law": "pure-pursuit"},
    )
    r = nav.simulate(s)
    assert (r.status, r.detail) == ("collision", "obstacles[0]")
    assert len(r.t) == 12  # the collision is on the chord from sample 10 to sample 11
    points = np.linalg.norm(r.state[:, :3] - s.workspace.obstacles[0].center_ned, axis=1) - 0.1
    assert points.min() > 0.09  # no sample is inside: only the chord check sees it
    assert_first_contact_is_the_end(r)


def test_kinematic_collision_with_the_boundary(paper):
    s = paper.with_overrides(start={"position": [140.0, 0.0, 0.0], "attitude_deg": [0, 0, 0]})
    r = nav.simulate(s, law=straight(5.0))
    assert r.status == "boundary" and r.detail.startswith("left the world sphere at t = ")
    assert_first_contact_is_the_end(r)
    # the boundary is r_world - vehicle radius = 148 from the centre: the last step crosses it
    assert r.state[-2, 0] < 148.0 <= r.state[-1, 0]


def test_kinematic_diverged_on_a_non_finite_command(paper):
    r = nav.simulate(paper, law=nan_law)
    assert r.status == "diverged" and r.detail == "non-finite state after t = 0.000 s"
    assert len(r.t) == 1


def test_kinematic_timeout(paper):
    r = nav.simulate(paper.with_overrides(simulation={"duration": 10.0}))
    assert r.status == "timeout" and r.t[-1] == 10.0
    assert r.summary()["capture"] is None


# --- the point-mass rungs -------------------------------------------------------------------

# a plausible closed-loop response and energy (the c172p's identified ones are near them)
PARAMS = ENERGY_PARAMS


def fly_rung(rung: str, scenario: nav.Scenario, profile, law=None):
    if law is None:
        mpu = Setup.of(scenario, profile).metres_per_unit
        law = make_law(scenario.law, scenario, vehicle_limits(profile, mpu))
    if rung == "envelope":
        return fly_envelope(Setup.of(scenario, profile), law)
    return fly_reduced(Setup.of(scenario, profile), law, PARAMS, profile.autopilot_settings.kind)


RUNGS = ["envelope", "reduced"]


@pytest.mark.parametrize("rung", RUNGS)
def test_rung_arrived_or_captured_by_the_alignment_at_capture(rung, near, c172p):
    assert_the_alignment_decides(
        fly_rung(rung, near, c172p), near, lambda s: fly_rung(rung, s, c172p)
    )


@pytest.mark.parametrize("rung", RUNGS)
def test_rung_collision_with_an_obstacle(rung, paper, c172p):
    s = paper.with_overrides(control={"law": "pure-pursuit"})
    r = fly_rung(rung, s, c172p)
    assert r.status == "collision" and r.detail.startswith("obstacles[")
    assert_first_contact_is_the_end(r)


@pytest.mark.parametrize("rung", RUNGS)
def test_rung_collision_with_the_boundary(rung, near, c172p):
    r = fly_rung(rung, near.with_overrides(start={"position": [140.0, 0.0, 0.0]}), c172p)
    assert r.status == "boundary" and r.detail.startswith("left the world sphere at t = ")
    assert_first_contact_is_the_end(r)


@pytest.mark.parametrize("rung", RUNGS)
def test_rung_ground(rung, near, c172p):
    """Trimmed 40 m above sea level (the rungs' terrain), the target 30 units below."""
    low = dataclasses.replace(c172p, trim=dataclasses.replace(c172p.trim, altitude_m=40.0))
    r = fly_rung(rung, near.with_overrides(target={"position": [0.0, 0.0, 30.0]}), low)
    assert r.status == "ground"
    assert_first_crossing_is_the_end(r.geodetic[:, 2], lambda h: h <= 0.0)


@pytest.mark.parametrize("rung", RUNGS)
def test_rung_diverged(rung, near, c172p):
    """NaN commands: the references are NaN, the point mass's state after the first step
    is not finite (the sample is not kept)."""
    r = fly_rung(rung, near, c172p, law=nan_law)
    assert (r.status, r.detail) == ("diverged", "non-finite state at t = 0.05 s")
    assert len(r.t) == 1


@pytest.mark.parametrize("rung", RUNGS)
def test_rung_timeout(rung, near, c172p):
    r = fly_rung(rung, near.with_overrides(flight={"duration": 3.0}), c172p)
    assert r.status == "timeout" and r.t[-1] == pytest.approx(3.0)


# --- the JSBSim flight ----------------------------------------------------------------------


@pytest.fixture(scope=shared)
def near_flight(near, c172p):
    return fly(near, c172p)


def test_flight_arrived_or_captured_by_the_alignment_at_capture(near, near_flight, c172p):
    assert_the_alignment_decides(near_flight, near, lambda s: fly(s, c172p), whole=True)
    # the loop's capture is the finish line's on the flown arrays
    cap = near_flight.summary()["capture"]
    assert near_flight.detail.startswith(f"entered the 5-unit sphere at t = {cap['t']:.2f} s")


def test_flight_collision_in_a_paper_bank_turn(c172p):
    """The paper's bank on ``cluttered.toml``: the c172p closes on obstacle 0 at ~0.05 units
    a step and touches it at t = 31.45 s. Between chord checks the loop skips steps while
    the travel since the last check is below the clearance it left; a skip distance that
    is too long lets the aircraft through the obstacle (found: into it by 3.96 units)."""
    s = nav.load_scenario(SCENARIOS / "cluttered.toml").with_overrides(flight={"bank": "paper"})
    r = fly(s, c172p)
    assert (r.status, r.detail) == ("collision", "obstacles[0]")
    assert_first_contact_is_the_end(r)
    assert r.t[-1] < 40.0


def test_flight_collision_on_a_chord_between_samples(near, c172p):
    """An obstacle of 0.02 units (0.7 m) centred on the chord between guidance samples 40
    and 41 (0.076 units apart): both samples are clear of it by 0.018 units, the step is
    not. Pure pursuit ignores obstacles, so the flight up to it is the one without it."""
    s = near.with_overrides(control={"law": "pure-pursuit"}, start={"position": [-25.0, 0, 0]},
                            flight={"duration": 5.0})  # fmt: skip
    free = fly(s, c172p)
    assert free.status == "timeout"
    mpu = free.metres_per_unit
    a, b = free.p_ned_m[40] / mpu, free.p_ned_m[41] / mpu
    hit = s.with_overrides(workspace={"vehicle_radius": 0.0},
                           obstacles=[{"center": list((a + b) / 2), "radius": 0.02}])  # fmt: skip
    r = fly(hit, c172p)
    assert (r.status, r.detail) == ("collision", "obstacles[0]")
    assert len(r.t) == 42 and np.array_equal(r.p_ned_m, free.p_ned_m[:42])
    assert np.linalg.norm(r.p_ned_m / mpu - (a + b) / 2, axis=1).min() > 0.035
    assert_first_contact_is_the_end(r)


def test_flight_collision_with_the_boundary(near, c172p):
    r = fly(near.with_overrides(start={"position": [140.0, 0.0, 0.0]}), c172p)
    assert r.status == "boundary" and r.detail.startswith("left the world sphere at t = ")
    assert_first_contact_is_the_end(r)


def test_flight_boundary_at_one_metre_per_unit(paper, c172p):
    """The paper's workspace at 1 m per unit is 150 m across: the c172p leaves it within a
    second (the issue's example; a collision before ``boundary`` was its own status)."""
    r = fly(paper.with_overrides(flight={"metres_per_unit": 1.0}), c172p)
    assert r.status == "boundary" and r.t[-1] < 2.0
    assert_first_contact_is_the_end(r)


def test_flight_ground(near, c172p):
    """Trimmed 40 m above the ground, the target 30 units below: the gear touches first."""
    low = dataclasses.replace(c172p, trim=dataclasses.replace(c172p.trim, altitude_m=40.0))
    r = fly(near.with_overrides(target={"position": [0.0, 0.0, 30.0]}), low)
    assert r.status == "ground" and r.detail.startswith("ground contact at t = ")
    assert 0.0 < r.h_agl_m[-1] < 5.0 and r.t[-1] < 15.0  # the wheels hang below the origin


def _with_envelope(profile, **changes):
    return dataclasses.replace(profile, envelope=dataclasses.replace(profile.envelope, **changes))


def test_flight_stall(near, c172p):
    """The classic loop has no alpha protection: a 90 deg turn at 100 kt needs more than
    a 3 deg angle of attack (TECS would protect it)."""
    s = near.with_overrides(start={"position": [-25.0, 0.0, 0.0], "attitude_deg": [0, 0, 90]})
    limit = math.radians(3.0)
    classic = c172p.with_overrides({"autopilot.kind": "classic"})
    r = fly(s, _with_envelope(classic, max_alpha_rad=limit))
    assert r.status == "stall" and r.detail.startswith("alpha 3.0 deg")
    assert_first_crossing_is_the_end(r.alpha_rad, lambda a: a > limit)


@pytest.mark.parametrize(
    "changes, quantity",
    [
        ({"upset_bank_rad": math.radians(20.0)}, "bank"),
        ({"max_load_factor": 1.3}, "n_z"),
        ({"min_load_factor": 0.8}, "n_z"),
    ],
    ids=["bank", "high-g", "low-g"],
)
def test_flight_upset(near, c172p, changes, quantity):
    """A 90 deg turn banks beyond 20 deg and pulls more than 1.3 g; the push-over to a
    target 30 units below unloads under 0.8 g."""
    s = near.with_overrides(start={"position": [-25.0, 0.0, 0.0], "attitude_deg": [0, 0, 90]})
    if "min_load_factor" in changes:
        s = near.with_overrides(target={"position": [0.0, 0.0, 30.0]})
    profile = _with_envelope(c172p, **changes)
    r = fly(s, profile)
    assert r.status == "upset" and r.detail.startswith("n_z ")
    env = profile.envelope
    if quantity == "bank":
        bank = r.euler_rad[:, 0]
        assert_first_crossing_is_the_end(bank, lambda b: np.abs(b) > env.upset_bank_rad)
    else:
        assert_first_crossing_is_the_end(
            r.load_factor, lambda n: (n < env.min_load_factor) | (n > env.max_load_factor)
        )


def test_flight_diverged(near, c172p):
    """NaN references: JSBSim's state is non-finite after the first guidance step."""
    r = fly(near, c172p, law=nan_law)
    assert (r.status, r.detail) == ("diverged", "non-finite aircraft state at t = 0.05 s")
    assert len(r.t) == 1  # the non-finite sample is not kept


@pytest.mark.parametrize("lateral", ["latched", "plain"])
def test_flight_timeout(near, c172p, lateral):
    r = fly(near.with_overrides(flight={"duration": 3.0, "lateral": lateral}), c172p)
    assert (r.status, r.detail) == ("timeout", "duration 3 s reached")
    assert r.t[-1] == 3.0 and len(r.t) == 61


def test_no_flight_ends_on_a_status_it_did_not_reach(near_flight):
    """Without a failure, every chord of a flight is clear and every limit held."""
    r, env = near_flight, near_flight.profile.envelope
    assert r.clearance_boundary.min() > 0.0
    assert r.alpha_rad.max() <= env.max_alpha_rad and r.h_agl_m.min() > 0.0
    assert env.min_load_factor <= r.load_factor.min() <= r.load_factor.max() <= env.max_load_factor


def test_a_calm_wind_has_no_negative_zeros():
    """summary.json must not read -0.0: a calm wind from the north is (0, 0, 0) exactly."""
    from nav.environment import wind_from_meteorological

    for from_deg in (0.0, 90.0, 180.0, 270.0):  # cos or sin negative: 0 * it is -0.0
        calm = wind_from_meteorological(0.0, from_deg, -0.0)
        assert [math.copysign(1.0, w) for w in calm] == [1.0] * 3, from_deg
    north = wind_from_meteorological(10.0, 0.0)
    assert north == pytest.approx((-10.0, 0.0, 0.0), abs=1e-12)


def test_wind_from_the_meteorological_direction():
    """From 60 deg (east-north-east) at 10 m/s, blowing towards 240 deg, 2 m/s upwards."""
    from nav.environment import wind_from_meteorological

    to = math.radians(240.0)
    assert wind_from_meteorological(10.0, 60.0, -2.0) == pytest.approx(
        (10.0 * math.cos(to), 10.0 * math.sin(to), -2.0), abs=1e-12
    )


@pytest.mark.parametrize(
    "radius, vehicle, obstacles, message",
    [
        (0.0, 1.0, [], r"^here: workspace\.radius: must be > 0, got 0$"),
        (math.inf, 1.0, [], r"radius: must be > 0, got inf"),
        (10.0, -0.5, [], r"^here: workspace\.vehicle_radius: must be in \[0, radius\), "
                         r"got -0.5$"),
        (10.0, 10.0, [], r"vehicle_radius: must be in \[0, radius\), got 10$"),
        (10.0, math.nan, [], r"vehicle_radius: must be in \[0, radius\), got nan$"),
        (10.0, 1.0, [((0.0, 0.0, math.nan), 1.0)],
         r"^here: obstacles\.0\.center: must be finite, got \[0, 0, nan\]$"),
        (10.0, 1.0, [((0.0, 0.0, 0.0), 0.0)],
         r"^here: obstacles\.0\.radius: must be > 0, got 0$"),
        (10.0, 1.0, [((0.0, 0.0, 8.0), 2.0)],
         r"^here: obstacles\.0: obstacle at \[0, 0, 8\] radius 2 does not lie inside "
         r"the world of radius 10$"),
        (10.0, 1.0, [((0.0, 0.0, 0.0), 1.0), ((0.0, 3.0, 0.0), 2.0)],
         r"^here: obstacles\.1: overlaps obstacles\.0 \(centres 3 apart, radii sum 3\)$"),
    ],
)  # fmt: skip
def test_impossible_workspaces_are_one_line_errors(radius, vehicle, obstacles, message):
    ws = nav.Workspace(radius, vehicle, tuple(nav.Obstacle(c, r) for c, r in obstacles))
    with pytest.raises(nav.ScenarioError, match=message):
        ws.validate("here")


def test_a_workspace_just_inside_its_limits_is_valid():
    """On the edge: an obstacle 0.001 inside the world, two 0.001 apart."""
    obstacles = (nav.Obstacle((0.0, 0.0, 7.999), 2.0), nav.Obstacle((0.0, 0.0, 0.0), 3.0),
                 nav.Obstacle((0.0, 0.0, -5.001), 2.0))  # fmt: skip
    nav.Workspace(10.0, 0.0, obstacles).validate()
    with pytest.raises(nav.ScenarioError, match=r"^scenario: obstacles\.0: obstacle at"):
        nav.Workspace(10.0, 0.0, (nav.Obstacle((0.0, 6.0, 8.0), 0.001),)).validate()


def test_the_capture_sphere_is_three_dimensional(near, c172p):
    """Started 4 units below the target's height, the c172p climbs into the sphere: the
    loop's capture time is the finish line's on the flown positions (height included)."""
    r = fly(near.with_overrides(start={"position": [-25.0, 0.0, 4.0]}), c172p)
    cap = r.summary()["capture"]
    assert r.status == "arrived" and cap["gamma_error_deg"] > 1.0
    assert r.detail.startswith(f"entered the 5-unit sphere at t = {cap['t']:.2f} s")
    i = int(np.searchsorted(r.t, cap["t"]))
    below = r.p_ned_m[i, 2] / r.metres_per_unit
    assert below > 0.5  # still below the target when it enters the sphere
