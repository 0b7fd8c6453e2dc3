"""Scenario keys at and beyond their bounds: each bad value is one ScenarioError naming the
file, the key, the bound and the value; each value on the closed side of a bound is read."""

import pytest

import nav
from tests.conftest import SCENARIOS, shared

WHERE = str(SCENARIOS / "paper.toml")


@pytest.fixture(scope=shared)
def base() -> nav.Scenario:
    return nav.load_scenario(SCENARIOS / "paper.toml")


@pytest.mark.parametrize(
    "table, key, value, message",
    [
        ("workspace", "radius", 0.0, "workspace.radius: must be > 0, got 0"),
        ("simulation", "position_tolerance", 0.0,
         "simulation.position_tolerance: must be > 0, got 0"),
        ("flight", "capture_radius", 0.0, "flight.capture_radius: must be > 0, got 0"),
        ("flight", "metres_per_unit", -2.0, "flight.metres_per_unit: must be > 0, got -2"),
        ("environment", "wind_down_mps", -30.0,
         "environment.wind_down_mps: must be in (-30, 30], got -30"),
        ("environment", "wind_speed_mps", 60.5,
         "environment.wind_speed_mps: must be in [0, 60], got 60.5"),
        ("sensors", "position_sigma_m", -1.0,
         "sensors.position_sigma_m: must be in [0, 1000], got -1"),
        # a radian key beyond ±2π names its _deg spelling
        ("target", "azimuth", 90.0, "target.azimuth: 90 rad is beyond ±2π; "
         "did you mean azimuth_deg = 90?"),
        ("target", "azimuth", -7, "target.azimuth: -7 rad is beyond ±2π; "
         "did you mean azimuth_deg = -7?"),
        ("start", "attitude", [0.0, 0.0, 45.0], "start.attitude: [0, 0, 45] rad is beyond ±2π; "
         "did you mean attitude_deg = [0, 0, 45]?"),
        ("target", "azimuth_deg", 400.0, "target.azimuth_deg: must be in [-360, 360], got 400"),
        ("start", "attitude_deg", [0.0, 0.0, -361.0],
         "start.attitude_deg.2: must be in [-360, 360], got -361"),
    ],
)  # fmt: skip
def test_a_value_beyond_its_bound_is_one_line(base, table, key, value, message):
    with pytest.raises(nav.ScenarioError) as err:
        base.with_overrides(**{table: {key: value}})
    assert str(err.value) == f"{WHERE}: {message}"


@pytest.mark.parametrize(
    "table, key, value, read",
    [
        ("flight", "capture_radius", 0.5, lambda s: s.flight.capture_radius),
        ("flight", "metres_per_unit", 20.0, lambda s: s.flight.metres_per_unit),
        ("environment", "wind_down_mps", -25.0, lambda s: -s.environment.wind_ned_mps[2]),
        ("sensors", "position_sigma_m", 0.0, lambda s: s.sensors.position_sigma_m),
        ("simulation", "position_tolerance", 1e-9, lambda s: s.simulation.position_tolerance),
    ],
)
def test_a_value_inside_its_bounds_is_read(base, table, key, value, read):
    assert abs(read(base.with_overrides(**{table: {key: value}}))) == abs(value)


def test_a_gust_needs_its_start_and_an_override_reaches_one_obstacle(base):
    gust = {"ramp_s": 1.0, "hold_s": 1.0, "decay_s": 1.0, "magnitude_mps": 2.0,
            "direction": [0.0, 0.0, -1.0]}  # fmt: skip
    with pytest.raises(nav.ScenarioError, match=r"environment\.gusts\.0\.start_s: missing$"):
        base.with_overrides(environment={"gusts": [gust]})
    s = base.with_overrides(environment={"gusts": [gust | {"start_s": 0.0}]})
    assert s.environment.gusts[0].start_s == 0.0
    s = base.with_overrides(obstacles={"1.radius": 4.0})
    assert [o.radius for o in s.workspace.obstacles] == [15.0, 4.0, 8.0]


def test_the_inner_loop_is_the_aircraft_profiles_not_the_scenarios(base):
    """``flight.autopilot`` left the scenario (nav holds no JSBSim run option): the old key
    is one line that says where the setting lives now."""
    with pytest.raises(nav.ScenarioError) as err:
        base.with_overrides(flight={"autopilot": "classic"})
    assert str(err.value).startswith(f"{WHERE}: flight.autopilot: the inner loop is the aircraft")
    assert "aircraft.autopilot.kind" in str(err.value)
