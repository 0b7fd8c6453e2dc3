"""Real air on every flight: wind, turbulence, gusts and sensor errors (scenario keys, the
JSBSim flight, the drifting twin, the logs, determinism)."""

import math
import subprocess
import sys

import numpy as np
import pytest

import nav
from dnfsim.log.reader import load_run
from dnfsim.runner import run_case
from fdm_bridge import Aircraft, GeoReference, InitialCondition, load_profile
from fdm_bridge.flight import fly
from fdm_bridge.samples import RECORD_FIELDS
from nav.environment import TURBULENCE_SEED_RANGE, derive_seed, wind_from_meteorological
from nav.law import LawOutput, checked_law
from nav.sensors import SensorParams, Sensors
from tests.conftest import ROOT, SCENARIOS, shared

pytestmark = pytest.mark.jsbsim  # flies JSBSim (`make test-fast` leaves it out)

FPS = 0.3048
MILSPEC_SIGMA_MPS = {3: 7.18 * FPS, 4: 10.44 * FPS}  # MIL-F-8785C, above 2000 ft


@pytest.fixture(scope=shared)
def approach():
    return nav.load_scenario(SCENARIOS / "c172p-approach.toml")


@pytest.fixture(scope="module")
def c172p():
    return load_profile("c172p")


@pytest.fixture(scope=shared)
def windy_flight(tmp_path_factory, approach):
    """Steady wind, moderate turbulence, a gust and noisy sensors, logged as dnfsim run does."""
    out = tmp_path_factory.mktemp("windy")
    s = approach.with_overrides(
        environment={
            "wind_speed_mps": 8.0, "wind_from_deg": 300.0, "turbulence": "moderate",
            "turbulence_seed": 77,
            "gusts": [{"start_s": 10.0, "ramp_s": 1.0, "hold_s": 2.0, "decay_s": 1.0,
                       "magnitude_mps": 6.0, "direction": [0.0, 0.0, -1.0]}],
        },
        sensors={"position_sigma_m": 5.0, "course_sigma_deg": 1.0, "latency_s": 0.1},
        flight={"duration": 60.0},
    )  # fmt: skip
    summary = run_case(s, "jsbsim:c172p", out, figures=True)
    return s, summary, load_run(out / "run.mcap"), out


def test_wind_triangle_on_the_logged_state(windy_flight):
    """Ground velocity minus the total wind is the air velocity: its norm is the true
    airspeed (turbulence included) at every sample, to 0.05 m/s."""
    _, _, run, _ = windy_flight
    state = run.channels["/jsbsim/state"]
    ground = np.column_stack([state["v_north"], state["v_east"], state["v_down"]])
    wind = np.column_stack([state["wind_north"], state["wind_east"], state["wind_down"]])
    air = np.linalg.norm(ground - wind, axis=1)
    assert np.max(np.abs(air - state["tas"])) < 0.05
    assert np.std(state["turbulence_down"]) > 0.5  # the turbulence is in it
    assert "heading" in state


def test_environment_in_the_summary_and_the_figures(windy_flight):
    s, summary, _, out = windy_flight
    env = summary["jsbsim"]["environment"]
    assert env["wind_speed_mps"] == pytest.approx(8.0) and env["wind_from_deg"] == pytest.approx(
        300
    )
    assert env["turbulence"] == "moderate" and env["gusts"] == 1
    assert 4.0 < env["total_wind_mean_mps"] < 12.0
    assert all(v > 0.5 for v in env["turbulence_rms_mps"].values())
    wind = summary["comparison"]["wind"]
    assert wind["crab_max_abs_deg"] > 2.0  # 8 m/s across a 55 m/s aircraft crabs ~5-8 deg
    assert "kinematic_drift" in summary and "comparison_drift" in summary
    sensors = summary["jsbsim"]["sensors"]
    assert sensors["enabled"] and 2.0 < sensors["rms_error"]["position_m"] < 25.0
    for name in ("flight_environment.png", "flight_sensed.png"):
        assert (out / name).stat().st_size > 0


def test_info_names_the_drifting_twin_once(windy_flight, capsys):
    """``dnfsim info`` names each model as its channels do: ``kinematic-drift`` (the
    summary's section ``kinematic_drift`` is not a second name)."""
    from dnfsim.cli import main

    _, _, _, out = windy_flight
    assert main(["info", str(out / "run.mcap")]) == 0
    text = capsys.readouterr().out
    assert "kinematic_drift" not in text
    status = next(line for line in text.splitlines() if line.startswith("status "))
    assert "kinematic-drift: " in status and "jsbsim: " in status
    assert "kinematic-drift: status" in text and "/kinematic-drift/state" in text


def test_the_gust_reaches_the_aircraft(windy_flight):
    """A 6 m/s 1-cosine updraft from t = 10 s: ramp 1 s, hold 2 s, decay 1 s."""
    _, _, run, _ = windy_flight
    st = run.channels["/jsbsim/state"]
    t, down = st["t"], st["wind_down"] - st["turbulence_down"]
    hold = (t > 11.2) & (t < 12.8)
    assert np.allclose(down[hold], -6.0, atol=0.05)  # up is -down
    assert np.allclose(down[(t > 2.0) & (t < 9.5)], 0.0, atol=1e-6)
    assert np.allclose(down[(t > 15.0)], 0.0, atol=1e-6)


@pytest.mark.parametrize("name", ["c172p", "J3Cub", "t6texan2", "f16"])
def test_trimmed_in_the_scenarios_wind(name, approach):
    """The [environment] wind reaches the trim: requested airspeed, no sideslip, the ground
    track along the start azimuth, the heading crabbed."""
    profile = load_profile(name)
    s = approach.with_overrides(environment={"wind_speed_mps": 9.0, "wind_from_deg": 45.0},
                                flight={"duration": 0.5})  # fmt: skip
    flight = fly(s, profile)
    start = flight.start_summary()
    assert start["trim_note"] is None
    cas = profile.trim.calibrated_airspeed_kts * 1852 / 3600
    assert start["calibrated_airspeed_mps"] == pytest.approx(cas, abs=0.02)
    assert abs(flight.beta_rad[0]) < math.radians(0.05)
    assert math.remainder(flight.course_rad[0] - s.start_attitude[2], math.tau) == pytest.approx(
        0.0, abs=1e-3
    )
    assert abs(flight.euler_rad[0, 2] - flight.course_rad[0]) > math.radians(2.0)


def test_drifting_twin_against_the_closed_form(approach):
    """A law that keeps a constant command: position(t) = p0 + (u J_I + wind) t exactly."""
    s = approach.with_overrides(obstacles=[], simulation={"duration": 10.0})
    azimuth, elevation, speed = 0.3, 0.05, 1.5
    law = checked_law(lambda n: LawOutput(speed, 0.0, elevation, azimuth), "constant",
                      s.control.k_phi, s.target_ned, s.target_azimuth)  # fmt: skip
    start = (-100.0, 20.0, 0.0, 0.0, elevation, azimuth)
    wind = (0.1, -0.2, 0.02)
    r = nav.simulate(s, law=law, wind_units=wind, start_state=start, model="kinematic-drift")
    axis = np.array(nav.body_axis(elevation, azimuth))
    expected = np.array(start[:3]) + np.outer(r.t, speed * axis + np.array(wind))
    np.testing.assert_allclose(r.state[:, :3], expected, atol=1e-9)
    np.testing.assert_allclose(r.velocity, np.tile(speed * axis + wind, (len(r.t), 1)))


TURBULENCE = [RECORD_FIELDS.index(f"turbulence_{axis}_mps") for axis in ("north", "east", "down")]


def test_turbulence_rms_within_the_milspec_band():
    """Straight flight held by the inner loop, 200 s, four seeds: the RMS of the turbulence
    over all axes within 20 % of the MIL-F-8785C sigma (the per-seed scatter is wider: the
    Dryden field's correlation time is ~10 s)."""
    profile = load_profile("c172p")
    with Aircraft(profile) as aircraft:
        for severity, sigma in MILSPEC_SIGMA_MPS.items():
            rms = []
            for seed in (31, 32, 33, 34):
                aircraft.start(InitialCondition(ref=GeoReference(h_m=1500.0)))
                aircraft.start_turbulence(severity, 0.0, seed)
                samples = []
                for _ in range(200 * 20):
                    aircraft.run(6)
                    rec = aircraft.raw_record()
                    samples.append([rec[i] for i in TURBULENCE])  # turbulence N, E, D fps
                rms.append(np.sqrt(np.mean(np.square(samples))) * FPS)
            assert np.mean(rms) == pytest.approx(sigma, rel=0.2), (severity, rms)


def _turbulent(approach, seed):
    return approach.with_overrides(
        environment={"turbulence": "light", "turbulence_seed": seed},
        sensors={"position_sigma_m": 3.0, "seed": 5}, flight={"duration": 30.0})  # fmt: skip


def test_same_seeds_same_flight_other_seeds_other_flight(approach, c172p):
    a, b = fly(_turbulent(approach, 101), c172p), fly(_turbulent(approach, 101), c172p)
    assert np.array_equal(a.p_ned_m, b.p_ned_m) and np.array_equal(a.sensed, b.sensed)
    c = fly(_turbulent(approach, 102), c172p)
    n = min(len(a.t), len(c.t))  # another air may end the flight at another time
    assert np.max(np.abs(c.p_ned_m[:n] - a.p_ned_m[:n])) > 1.0
    # and in another process, bit for bit
    script = (
        "import sys, numpy as np, nav\nfrom fdm_bridge import load_profile\n"
        "from fdm_bridge.flight import fly\n"
        "s = nav.load_scenario(sys.argv[1]).with_overrides(environment={'turbulence': 'light',"
        " 'turbulence_seed': 101}, sensors={'position_sigma_m': 3.0, 'seed': 5},"
        " flight={'duration': 30.0})\n"
        "sys.stdout.buffer.write(fly(s, load_profile('c172p')).p_ned_m.tobytes())\n"
    )
    out = subprocess.run([sys.executable, "-c", script, str(SCENARIOS / "c172p-approach.toml")],
                         cwd=ROOT, capture_output=True, timeout=300, check=True).stdout  # fmt: skip
    assert np.array_equal(np.frombuffer(out).reshape(-1, 3), a.p_ned_m)


def test_seeds_are_derived_and_mapped_into_jsbsims_range():
    lo, hi = TURBULENCE_SEED_RANGE
    seeds = {derive_seed(s, "turbulence") for s in (None, 0, 1, 2, 2**40)}
    assert all(lo <= x <= hi for x in seeds) and len(seeds) == 4  # None and 0 are the same
    assert derive_seed(7, "turbulence") != derive_seed(7, "sensors")
    assert derive_seed(7, "turbulence") == derive_seed(7, "turbulence")


def test_sensor_noise_statistics_bias_hold_and_latency():
    """sigma and bias of every channel, the GPS-like hold, the latency as a pure delay."""
    p = SensorParams(position_sigma_m=4.0, attitude_sigma_deg=2.0, course_sigma_deg=3.0,
                     airspeed_sigma_mps=1.5, position_bias_m=(10.0, 0.0, -5.0),
                     course_bias_deg=1.0)  # fmt: skip
    mpu = 20.0
    sensors = Sensors(p, 0.05, mpu, seed=9)
    truth = (1.0, 2.0, 3.0, 0.1, 0.2, 0.3, 50.0)
    seen = np.array([sensors(i * 0.05, truth) for i in range(20000)])
    err = seen - np.array(truth)
    np.testing.assert_allclose(err.mean(axis=0), [0.5, 0.0, -0.25, 0, 0, math.radians(1), 0],
                               atol=0.02)  # fmt: skip
    np.testing.assert_allclose(err.std(axis=0), [0.2, 0.2, 0.2, math.radians(2), math.radians(2),
                                                 math.radians(3), 1.5], rtol=0.03)  # fmt: skip
    # a 1 Hz fix holds the position for 20 samples at 20 Hz, the rest changes every sample
    held = Sensors(SensorParams(position_sigma_m=4.0, attitude_sigma_deg=1.0,
                                update_rate_hz=1.0), 0.05, mpu, seed=9)  # fmt: skip
    seen = np.array([held(i * 0.05, truth) for i in range(100)])
    assert len(np.unique(seen[:, 0])) == 5 and len(np.unique(seen[:, 3])) == 100
    # latency: the sensed position lags the true one by exactly the latency
    lag = Sensors(SensorParams(latency_s=0.3), 0.05, mpu, seed=1)
    path = [(0.1 * i, 0.0, 0.0, 0.0, 0.0, 0.0, 50.0) for i in range(50)]
    seen = np.array([lag(i * 0.05, s) for i, s in enumerate(path)])
    np.testing.assert_array_equal(seen[6:, 0], np.array(path)[:-6, 0])
    assert np.all(seen[:6, 0] == 0.0)  # before the first delayed sample: the first one


def test_the_law_sees_the_sensors_and_statuses_use_the_truth(approach, c172p):
    s = approach.with_overrides(sensors={"position_sigma_m": 30.0, "latency_s": 0.2, "seed": 3},
                                flight={"duration": 20.0})  # fmt: skip
    f = fly(s, c172p)
    seen_x = f.sensed[:, 0]
    true_x = f.p_units[:, 0]
    assert np.std(seen_x - true_x) > 0.3  # 30 m at 36 m/unit
    # the clearances are the true path's
    from fdm_bridge.flight import clearances

    obs, bound = clearances(s, f.metres_per_unit, f.p_ned_m)
    np.testing.assert_array_equal(obs, f.clearance_obstacles)


BAD = {
    "negative wind": ({"environment": {"wind_speed_mps": -3.0, "wind_from_deg": 0.0}},
                      "environment.wind_speed_mps: must be in [0, 60], got -3"),
    "absurd wind": ({"environment": {"wind_speed_mps": 70.0, "wind_from_deg": 0.0}},
                    "environment.wind_speed_mps: must be in [0, 60], got 70"),
    "no direction": ({"environment": {"wind_speed_mps": 5.0}},
                     "environment.wind_from_deg: missing"),
    "two spellings": ({"environment": {"wind_speed_mps": 5.0, "wind_from_deg": 0.0,
                                       "wind_ned_mps": [1.0, 0.0, 0.0]}},
                      "environment.wind_ned_mps: give wind_ned_mps or"),
    "unknown turbulence": ({"environment": {"turbulence": "wild"}},
                           "environment.turbulence: must be one of none, light, moderate"),
    "seed out of range": ({"environment": {"turbulence": "light", "turbulence_seed": 2**31}},
                          "environment.turbulence_seed: must be in [1, 2147483646], "
                          "got 2147483648"),
    "gusts overlap": ({"environment": {"gusts": [
        {"start_s": 1.0, "ramp_s": 1.0, "decay_s": 1.0, "magnitude_mps": 3.0,
         "direction": [0, 0, 1]},
        {"start_s": 2.0, "ramp_s": 1.0, "decay_s": 1.0, "magnitude_mps": 3.0,
         "direction": [1, 0, 0]}]}},
        "environment.gusts.1.start_s: starts at 2 s, before gusts.0 ends at 3 s"),
    "latency": ({"sensors": {"latency_s": 0.07}},
                "sensors.latency_s: 0.07 s is not a multiple of the guidance period 0.05 s"),
    "negative sigma": ({"sensors": {"position_sigma_m": -1.0}},
                       "sensors.position_sigma_m: must be in [0, 1000], got -1"),
    "unknown key": ({"sensors": {"gps_sigma": 1.0}},
                    "sensors.gps_sigma: unknown key; did you mean position_sigma_m?"),
}  # fmt: skip


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_environment_and_sensor_keys_are_one_line_errors(approach, case):
    """As a scenario file would hold them (an override would replace the other spelling)."""
    tables, message = BAD[case]
    data = approach.to_dict() | tables
    with pytest.raises(nav.ScenarioError) as err:
        nav.scenario_from_dict(data, "s.toml")
    assert str(err.value).startswith("s.toml: ") and message in str(err.value)
    assert "\n" not in str(err.value)


def test_wind_spellings_agree():
    assert wind_from_meteorological(10.0, 270.0) == pytest.approx((0.0, 10.0, 0.0), abs=1e-12)
    assert wind_from_meteorological(10.0, 0.0) == pytest.approx((-10.0, 0.0, 0.0), abs=1e-12)
    s = nav.load_scenario(SCENARIOS / "paper.toml")
    a = s.with_overrides(environment={"wind_speed_mps": 6.0, "wind_from_deg": 135.0})
    b = a.with_overrides(environment={"wind_ned_mps": list(a.environment.wind_ned_mps)})
    assert b.environment.wind_ned_mps == a.environment.wind_ned_mps
    assert b.environment.wind_from_deg == pytest.approx(135.0)
    assert "wind_speed_mps" not in b.to_dict()["environment"]  # the override replaced it


def test_sensors_add_the_seeded_noise_and_biases_and_hold_the_fix():
    """The sensor model in closed form: truth + bias + row i of the seeded normal draws
    times the sigmas; the position is a fix taken every 1 / update_rate_hz = 0.25 s."""
    params = SensorParams(position_sigma_m=3.0, attitude_sigma_deg=1.0, course_sigma_deg=2.0,
                          airspeed_sigma_mps=0.5, position_bias_m=(1.0, 2.0, 3.0),
                          attitude_bias_deg=(4.0, 5.0), course_bias_deg=6.0,
                          airspeed_bias_mps=0.7, update_rate_hz=4.0)  # fmt: skip
    sensors = Sensors(params, 0.05, 36.0, 9)
    sigma = np.array([3.0 / 36] * 3 + [math.radians(1.0)] * 2 + [math.radians(2.0), 0.5])
    bias = np.array([1 / 36, 2 / 36, 3 / 36, *np.radians([4.0, 5.0, 6.0]), 0.7])
    rows = np.random.default_rng(9).standard_normal((1024, 7)) * sigma
    fix = None
    for i in range(8):
        t = i * 0.05
        truth = np.array([i, 2.0 * i, -i, 0.1 * i, 0.01, 0.2, 50.0 + i])
        seen = np.array(sensors(t, tuple(truth)))
        expected = truth + bias + rows[i]
        if i in (0, 5):  # fixes at t = 0 and 0.25 s
            fix = expected[:3]
        np.testing.assert_allclose(seen[3:], expected[3:], rtol=1e-12)
        np.testing.assert_allclose(seen[:3], fix, rtol=1e-12)


def test_derived_seeds_are_the_seed_sequence_of_the_scenario_seed_and_the_stream():
    from nav.environment import TURBULENCE_SEED_RANGE, derive_seed

    lo, hi = TURBULENCE_SEED_RANGE
    for seed, stream in [(None, "turbulence"), (7, "turbulence"), (7, "sensors"), (2**40, "x")]:
        tag = int.from_bytes(stream.encode(), "little")
        state = np.random.SeedSequence([seed or 0, tag]).generate_state(1)[0]
        assert derive_seed(seed, stream) == int(state) % (hi - lo + 1) + lo
    assert derive_seed(None, "sensors") == derive_seed(0, "sensors")
