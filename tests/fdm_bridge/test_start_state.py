"""The JSBSim flight starts where its kinematic twin starts (issue: start-state bias).

Elevation clipped into the profile's sustained flight-path range, bank into its bank limit,
course at the scenario's azimuth; every profile, climbing, descending, clipped and banked.
"""

import math

import pytest

import nav
from fdm_bridge import Aircraft, list_profiles, load_profile
from fdm_bridge.setup import Setup
from tests.conftest import SCENARIOS

pytestmark = pytest.mark.jsbsim  # flies JSBSim (`make test-fast` leaves it out)

PROFILES = list_profiles()


def _scenario(attitude_deg):
    base = nav.load_scenario(SCENARIOS / "paper.toml")
    return base.with_overrides(start={"attitude_deg": list(attitude_deg)})


def _flown_start(profile_name, attitude_deg):
    profile = load_profile(profile_name)
    scenario = _scenario(attitude_deg)
    initial = Setup.of(scenario, profile).initial_condition
    with Aircraft(profile) as aircraft:
        state = aircraft.start(initial)
        note = aircraft.start_note
    return profile, initial, state, note


def _sustained(profile, scenario):
    """The start's sustained range: the climb table at the trim airspeed, wings level and
    the start altitude (what the adapter and TECS clip to)."""
    from fdm_bridge.setup import climb_limits_of, geo_reference

    mpu = profile.metres_per_unit
    h = geo_reference(scenario, profile, mpu).h_m - scenario.start_ned[2] * mpu
    cas = profile.trim.calibrated_airspeed_kts * 1852 / 3600
    descent, climb = climb_limits_of(profile, profile.autopilot_settings.kind)(cas, 0.0, h)
    return -descent, climb


@pytest.mark.parametrize("name", PROFILES)
@pytest.mark.parametrize(
    "attitude_deg",
    [(0.0, 3.0, 30.0), (0.0, -5.0, 200.0), (0.0, 45.0, -270.0), (0.0, -60.0, 10.0)],
    ids=["climb", "descent", "clipped-climb", "clipped-descent"],
)
def test_start_flight_path_angle_and_course(name, attitude_deg):
    profile, initial, state, note = _flown_start(name, attitude_deg)
    lo, hi = _sustained(profile, _scenario(attitude_deg))
    asked = math.radians(attitude_deg[1])
    expected = min(max(asked, lo), hi)
    assert initial.gamma_rad == pytest.approx(expected, abs=1e-12)
    if note is None:  # JSBSim trimmed the start asked
        assert state.gamma_rad == pytest.approx(expected, abs=math.radians(0.05))
    else:  # it could not (the start says so), and flies the nearest level start
        assert "cannot trim" in note
        assert abs(state.gamma_rad) < abs(expected)
    course = math.radians(attitude_deg[2])
    assert math.remainder(state.course_rad - course, math.tau) == pytest.approx(0.0, abs=1e-3)


@pytest.mark.parametrize("name", PROFILES)
@pytest.mark.parametrize("bank_deg", [20.0, -30.0, 80.0], ids=["right", "left", "clipped"])
def test_start_bank(name, bank_deg):
    profile, initial, state, note = _flown_start(name, (bank_deg, 0.0, 45.0))
    limit = profile.envelope.max_bank_rad
    expected = min(max(math.radians(bank_deg), -limit), limit)
    assert initial.bank_rad == pytest.approx(expected, abs=1e-12)
    if abs(bank_deg) < 45.0:
        assert note is None  # every profile trims a 20 / 30 deg turn
    if note is None:
        assert state.euler_rad[0] == pytest.approx(expected, abs=math.radians(0.1))
    else:  # JSBSim could not trim the clipped bank: half of it, and the start says so
        assert "cannot trim" in note and "bank 22.5 deg" in note
        assert state.euler_rad[0] == pytest.approx(expected / 2, abs=math.radians(0.1))


def test_start_summary_says_what_was_clipped():
    from fdm_bridge.flight import fly

    scenario = _scenario((0.0, 45.0, -270.0)).with_overrides(flight={"duration": 1.0})
    flight = fly(scenario, load_profile("c172p"))
    start = flight.summary()["start"]
    assert start["clipped"] == {"gamma": True, "bank": False}
    assert start["requested_gamma_deg"] == pytest.approx(5.0)
    assert start["flown_gamma_deg"] == pytest.approx(5.0, abs=0.05)


@pytest.mark.parametrize("name", PROFILES)
@pytest.mark.parametrize(
    "wind_ned", [(-8.0, 6.0, 0.0), (0.0, 10.0, 1.5)], ids=["crosswind", "east-downdraft"]
)
def test_start_trimmed_in_wind(name, wind_ned):
    """Requested calibrated airspeed, zero sideslip, ground track along the course (the
    heading crabbed into the wind), and it stays there for 30 s with the loop holding it."""
    import dataclasses

    from fdm_bridge.aircraft import KT_TO_MPS

    profile = load_profile(name)
    still = Setup.of(_scenario((0.0, 0.0, 30.0)), profile).initial_condition
    initial = dataclasses.replace(still, wind_ned_mps=wind_ned)
    with Aircraft(profile) as aircraft:
        s0 = aircraft.start(initial)
        assert aircraft.start_note is None
        aircraft.run(30 * 120)
        s1 = aircraft.state()
    cas = profile.trim.calibrated_airspeed_kts * KT_TO_MPS
    assert s0.calibrated_airspeed_mps == pytest.approx(cas, abs=0.01)
    assert abs(s0.beta_rad) < math.radians(0.01)
    assert s0.course_rad == pytest.approx(math.radians(30.0), abs=math.radians(0.01))
    w_n, w_e = wind_ned[0], wind_ned[1]
    crosswind = -w_n * math.sin(math.radians(30.0)) + w_e * math.cos(math.radians(30.0))
    crab = math.asin(crosswind / s0.airspeed_mps)
    assert s0.euler_rad[2] == pytest.approx(math.radians(30.0) - crab, abs=math.radians(0.05))
    for s in (s0, s1):  # the ground velocity is the air velocity plus the wind
        assert math.remainder(s.course_rad - math.radians(30.0), math.tau) == pytest.approx(
            0.0, abs=math.radians(0.5)
        )
    assert s1.calibrated_airspeed_mps == pytest.approx(cas, abs=0.5)
