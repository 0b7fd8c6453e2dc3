"""The scenario file layer: the writer is lossless (``load(dump(s)) == s`` for every key,
tested with hypothesis across every table), a radian key beyond ±2π names its ``_deg``
spelling, and ``--set`` options that collide or that a flight cannot fly are one line
naming the ``--set``."""

import dataclasses
import math
import tomllib

import pytest
import tomli_w
from hypothesis import given
from hypothesis import strategies as st

import nav
from dnfsim.batch.cases import prepare_cases
from dnfsim.batch.file import BatchError, load_batch
from fdm_bridge import check_guidance_rate
from nav.environment import GUST_FRAMES, TURBULENCE_LEVELS, TURBULENCE_SEED_RANGE
from nav.law import BUILTIN
from nav.scenario_edit import scenario_to_dict
from tests.conftest import SCENARIOS


def floats(lo: float, hi: float, **kw) -> st.SearchStrategy[float]:
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False, **kw)


def maybe(draw, table: dict, key: str, strategy: st.SearchStrategy) -> None:
    if draw(st.booleans()):
        table[key] = draw(strategy)


@st.composite
def scenario_tables(draw) -> dict:
    """The tables of a valid scenario: every table, every spelling, random values inside
    their bounds (a fixed layout scaled by the world's radius keeps the geometry free)."""
    r = draw(floats(50.0, 500.0))
    data: dict = {"name": draw(st.text(min_size=1).filter(str.strip))}
    maybe(draw, data, "description", st.text())
    maybe(draw, data, "seed", st.integers(0, 2**63 - 1))
    data["workspace"] = {"radius": r, "vehicle_radius": draw(floats(0.0, 2.0))}
    n = draw(st.integers(0, 2))
    data["obstacles"] = [
        {"center": [0.0, side * 0.5 * r, 0.0], "radius": draw(floats(1.0, 0.1 * r))}
        for side in (1, -1)[:n]
    ]
    start: dict = {"position": [-0.6 * r, 0.0, 0.1 * r]}
    angle = floats(-2 * math.pi, 2 * math.pi)
    elevation = floats(-1.5, 1.5)
    if draw(st.booleans()):
        start["attitude"] = [draw(angle), draw(elevation), draw(angle)]
    elif draw(st.booleans()):
        start["attitude_deg"] = [draw(floats(-360, 360)), draw(floats(-85, 85)),
                                 draw(floats(-360, 360))]  # fmt: skip
    target: dict = {"position": [draw(floats(0.2, 0.4)) * r, 0.0, 0.0]}
    key, value = draw(st.sampled_from([("azimuth", angle), ("azimuth_deg", floats(-360, 360))]))
    maybe(draw, target, key, value)
    data |= {"start": start, "target": target}
    nv: dict = {}
    maybe(draw, nv, "k", floats(1.0, 50.0))
    maybe(draw, nv, "eps_nh", floats(1e-6, 1.0))
    ct: dict = {}
    if draw(st.booleans()):
        ct["k_u"] = draw(floats(1e-3, 100.0))
    else:
        maybe(draw, ct, "k_u_speed_one_unit_behind", floats(1e-3, 10.0))
    maybe(draw, ct, "k_z", floats(0.0, 10.0))
    maybe(draw, ct, "k_phi", st.lists(floats(1e-3, 1000.0), min_size=3, max_size=3))
    maybe(draw, ct, "rate_hz", floats(1.0, 200.0))
    maybe(draw, ct, "u_max", st.one_of(st.just(0.0), floats(1e-3, 100.0)))
    maybe(draw, ct, "bank_law", st.sampled_from(nav.control.BANK_LAWS))
    maybe(draw, ct, "bank_fade", floats(1e-6, 10.0))
    maybe(draw, ct, "law", st.sampled_from(sorted(BUILTIN)))
    maybe(draw, ct, "safety", st.sampled_from(nav.safety.SAFETY_MODES))
    maybe(draw, ct, "safety_margin", floats(1e-3, 100.0))
    maybe(draw, ct, "safety_turn_lag_s", floats(0.0, 10.0))
    sm: dict = {}
    maybe(draw, sm, "duration", floats(1.0, 1000.0))
    maybe(draw, sm, "position_tolerance", floats(1e-9, 1.0))
    maybe(draw, sm, "angle_tolerance_deg", floats(1e-3, 180.0))
    data |= {"navigation": nv, "control": ct, "simulation": sm}
    data["flight"] = flight = draw(flight_table())
    data["environment"] = draw(environment_table())
    data["sensors"] = draw(sensors_table(flight.get("guidance_rate_hz", 20.0)))
    return data


@st.composite
def flight_table(draw) -> dict:
    fl: dict = {}
    maybe(draw, fl, "capture_radius", floats(0.1, 50.0))
    maybe(draw, fl, "heading_tolerance_deg", floats(0.1, 180.0))
    maybe(draw, fl, "gamma_tolerance_deg", floats(0.1, 90.0))
    maybe(draw, fl, "bank", st.sampled_from(nav.scenario.BANK_MODES))
    maybe(draw, fl, "metres_per_unit", floats(0.1, 1000.0))
    maybe(draw, fl, "duration", floats(1.0, 1000.0))
    maybe(draw, fl, "guidance_rate_hz", st.sampled_from([10.0, 20.0, 30.0, 40.0, 60.0]))
    maybe(draw, fl, "gate_radius", floats(0.1, 50.0))
    maybe(draw, fl, "fly_past_s", floats(0.0, 1e4))
    maybe(draw, fl, "twin_start", st.sampled_from(nav.scenario.TWIN_STARTS))
    maybe(draw, fl, "lateral", st.sampled_from(nav.scenario.LATERAL_MODES))
    return fl


@st.composite
def environment_table(draw) -> dict:
    env: dict = {}
    if draw(st.booleans()):
        env["wind_ned_mps"] = [draw(floats(-40.0, 40.0)), draw(floats(-40.0, 40.0)),
                               draw(floats(-30.0, 30.0))]  # fmt: skip
    else:
        maybe(draw, env, "wind_speed_mps", floats(0.0, 60.0))
        if "wind_speed_mps" in env or draw(st.booleans()):
            env["wind_from_deg"] = draw(floats(-720.0, 720.0))
        maybe(draw, env, "wind_down_mps", floats(-29.9, 30.0))
    if draw(st.booleans()):
        maybe(draw, env, "turbulence", st.sampled_from(sorted(TURBULENCE_LEVELS)))
    else:
        maybe(draw, env, "turbulence_severity", st.integers(0, 7))
        maybe(draw, env, "turbulence_wind_20ft_mps", floats(0.0, 60.0))
    maybe(draw, env, "turbulence_seed", st.integers(*TURBULENCE_SEED_RANGE))
    gusts, t = [], 0.0
    for _ in range(draw(st.integers(0, 3))):
        gust = {"start_s": t + draw(floats(0.0, 100.0)), "ramp_s": draw(floats(0.01, 10.0)),
                "decay_s": draw(floats(0.01, 10.0)), "magnitude_mps": draw(floats(0.01, 60.0)),
                "direction": [draw(floats(-1.0, 1.0)), draw(floats(-1.0, 1.0)), 1.0]}  # fmt: skip
        maybe(draw, gust, "hold_s", floats(0.0, 10.0))
        maybe(draw, gust, "frame", st.sampled_from(sorted(GUST_FRAMES)))
        gusts.append(gust)
        t = gust["start_s"] + gust["ramp_s"] + gust.get("hold_s", 0.0) + gust["decay_s"] + 1.0
    if gusts:
        env["gusts"] = draw(st.permutations(gusts))  # any order: the parser sorts them
    return env


@st.composite
def sensors_table(draw, guidance_rate_hz: float) -> dict:
    sn: dict = {}
    for key, hi in (("position_sigma_m", 1000.0), ("attitude_sigma_deg", 30.0),
                    ("course_sigma_deg", 30.0), ("airspeed_sigma_mps", 30.0)):  # fmt: skip
        maybe(draw, sn, key, floats(0.0, hi))
    maybe(draw, sn, "position_bias_m", st.lists(floats(-1000, 1000), min_size=3, max_size=3))
    maybe(draw, sn, "attitude_bias_deg", st.lists(floats(-30, 30), min_size=2, max_size=2))
    maybe(draw, sn, "course_bias_deg", floats(-30.0, 30.0))
    maybe(draw, sn, "airspeed_bias_mps", floats(-30.0, 30.0))
    maybe(draw, sn, "latency_s", st.integers(0, 5).map(lambda n: n / guidance_rate_hz))
    maybe(draw, sn, "update_rate_hz", floats(0.1, guidance_rate_hz))
    maybe(draw, sn, "seed", st.integers(0, 2**63 - 1))
    return sn


@given(scenario_tables())
def test_the_writer_is_lossless_for_every_key(data):
    s = nav.scenario_from_dict(data, "gen.toml")
    written = scenario_to_dict(s)  # every setting, as a scenario built in code is written
    assert nav.scenario_from_dict(tomllib.loads(tomli_w.dumps(written)), "gen.toml") == s
    assert set(written["environment"]) >= {"wind_ned_mps"}
    assert written["control"]["law"] == s.law


@given(scenario_tables())
def test_dump_then_load_gives_the_scenario_back(tmp_path_factory, data):
    s = nav.scenario_from_dict(data, "gen.toml")
    folder = tmp_path_factory.mktemp("dump")
    for scenario in (s, dataclasses.replace(s, tables={})):  # as read, and as built in code
        back = nav.load_scenario(nav.dump_scenario(scenario, folder / "s.toml"))
        assert dataclasses.replace(back, source=s.source, text=s.text) == s


def test_wind_sensors_and_law_survive_the_writer(tmp_path):
    """The issue's example: 5 m/s of wind and pure-pursuit read back as written."""
    paper = nav.load_scenario(SCENARIOS / "paper.toml")
    s = paper.with_overrides(
        environment={"wind_speed_mps": 5.0, "wind_from_deg": 270.0, "turbulence": "light"},
        sensors={"position_sigma_m": 3.0, "latency_s": 0.1},
        control={"law": "pure-pursuit"},
    )
    built = dataclasses.replace(s, tables={})
    back = nav.load_scenario(nav.dump_scenario(built, tmp_path / "s.toml"))
    assert back.law == "pure-pursuit" and back.environment == s.environment
    assert back.environment.wind_speed_mps == pytest.approx(5.0)
    assert back.sensors == s.sensors and back.sensors.latency_s == 0.1


# --- radians and their _deg spelling ------------------------------------------------------


def test_angles_on_the_bounds_are_read(paper):
    assert paper.with_overrides(target={"azimuth": -2 * math.pi}).target_azimuth == -2 * math.pi
    assert paper.with_overrides(target={"azimuth_deg": 360}).target_azimuth == 2 * math.pi


def test_a_sweep_of_a_radian_key_is_checked_too(tmp_path):
    (tmp_path / "paper.toml").write_text((SCENARIOS / "paper.toml").read_text())
    path = tmp_path / "b.toml"
    path.write_text('name = "b"\nmodels = ["kinematic"]\nscenarios = ["paper.toml"]\n'
                    '[sweep]\n"target.azimuth" = [0.5, 90]\n')  # fmt: skip
    with pytest.raises(BatchError, match=r"sweep.'target.azimuth' = 90: .*target\.azimuth: "
                       r"90 rad is beyond ±2π; did you mean azimuth_deg = 90\?$"):  # fmt: skip
        prepare_cases(load_batch(path))


# --- --set -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("items", "message"),
    [
        (["target.azimuth=1", "target.azimuth_deg=45"],
         "--set target.azimuth=1 --set target.azimuth_deg=45: two spellings of one setting; "
         "give one"),
        (["navigation.k=3", "control.k_z=0", "navigation.k=4"],
         "--set navigation.k=3 --set navigation.k=4: the same key; give one"),
        (["environment.wind_speed_mps=5", "environment.wind_ned_mps=[1, 0, 0]"],
         "--set environment.wind_speed_mps=5 --set environment.wind_ned_mps=[1, 0, 0]: two "
         "spellings of one setting; give one"),
    ],
)  # fmt: skip
def test_two_sets_of_one_setting_are_an_error(paper, items, message):
    with pytest.raises(nav.ScenarioError) as err:
        nav.with_settings(paper, items)
    assert str(err.value) == message


def test_two_sets_of_different_settings_are_fine(paper):
    s = nav.with_settings(paper, ["environment.wind_speed_mps=5", "environment.wind_from_deg=90"])
    assert s.environment.wind_speed_mps == pytest.approx(5.0)


def test_a_guidance_rate_jsbsim_cannot_fly_names_the_set(paper, tmp_path):
    rate = "flight.guidance_rate_hz: must divide the JSBSim rate 120 Hz (e.g. 10, 20, 30, 40, "
    with pytest.raises(nav.ScenarioError) as err:
        nav.with_settings(paper, ["flight.guidance_rate_hz=7"], check_guidance_rate)
    assert str(err.value) == f"--set flight.guidance_rate_hz=7: {rate}60), got 7"
    assert nav.with_settings(paper, ["flight.guidance_rate_hz=7"]).flight.guidance_rate_hz == 7
    # the file's own rate is blamed on the file, and a --set may repair it
    bad = nav.load_scenario(nav.dump_scenario(
        paper.with_overrides(flight={"guidance_rate_hz": 7.0}), tmp_path / "bad.toml"))  # fmt: skip
    with pytest.raises(nav.ScenarioError) as err:
        nav.with_settings(bad, [], check_guidance_rate)
    assert str(err.value) == f"{tmp_path / 'bad.toml'}: {rate}60), got 7"
    fixed = nav.with_settings(bad, ["flight.guidance_rate_hz=30"], check_guidance_rate)
    assert fixed.flight.guidance_rate_hz == 30.0


def batch_file(folder, models: str, sweep: str = "", flight: str = ""):
    """A batch of paper.toml (``flight``: a ``[flight]`` table added to it)."""
    (folder / "paper.toml").write_text((SCENARIOS / "paper.toml").read_text() + flight)
    path = folder / "b.toml"
    path.write_text(f'name = "b"\nmodels = {models}\nscenarios = ["paper.toml"]\n{sweep}')
    return path


def test_a_batch_checks_the_guidance_rate_of_its_flights(tmp_path):
    rate = "flight.guidance_rate_hz: must divide the JSBSim rate 120 Hz (e.g. 10, 20, 30, 40, 60)"
    sweep = '[sweep]\n"flight.guidance_rate_hz" = [20, 7]\n'
    with pytest.raises(BatchError) as err:
        prepare_cases(load_batch(batch_file(tmp_path, '["kinematic", "jsbsim:c172p"]', sweep)))
    assert str(err.value).startswith(
        f"{tmp_path / 'b.toml'}: sweep.'flight.guidance_rate_hz' = 7: "
    )
    assert str(err.value).endswith(f"{rate}, got 7")
    # the kinematic model has no JSBSim rate; a scenario file's own rate is its cases' error
    assert len(prepare_cases(load_batch(batch_file(tmp_path, '["kinematic"]', sweep)))) == 2
    path = batch_file(tmp_path, '["jsbsim:c172p"]', flight="\n[flight]\nguidance_rate_hz = 7\n")
    (case,) = prepare_cases(load_batch(path))
    assert case.error == f"{tmp_path / 'paper.toml'}: {rate}, got 7"
    generated = tmp_path / "g.toml"  # fields drawn around that scenario: the batch's error
    generated.write_text(
        'name = "g"\nseed = 1\nmodels = ["jsbsim:c172p"]\n[generator]\ncount = 1\n'
        'base = "paper.toml"\nobstacles = 0\nobstacle_radius = [1, 2]\n'
    )
    with pytest.raises(BatchError) as err:
        prepare_cases(load_batch(generated))
    assert str(err.value) == f"{generated}: generator: scenario g-0000: {rate}, got 7"


# --- [control] safety -----------------------------------------------------------------------


def test_the_safety_keys_are_read_unset_by_default(paper):
    assert paper.safety == nav.safety.SafetyParams("none", None, None)  # the profile's
    s = nav.with_settings(paper, ["control.safety=backup", "control.safety_margin=3",
                                  "control.safety_turn_lag_s=0"])  # fmt: skip
    assert s.safety == nav.safety.SafetyParams("backup", 3.0, 0.0)


@pytest.mark.parametrize(
    ("key", "value", "problem"),
    [
        ("safety", "backpu", 'control.safety: must be one of none, backup, got "backpu"; '
         "did you mean backup?"),
        ("safety_margin", 0.0, "control.safety_margin: must be > 0, got 0"),
        ("safety_turn_lag_s", -1.0, "control.safety_turn_lag_s: must be >= 0, got -1"),
    ],
)  # fmt: skip
def test_a_bad_safety_key_is_one_line(paper, key, value, problem):
    with pytest.raises(nav.ScenarioError) as err:
        paper.with_overrides(control={key: value})
    assert str(err.value) == f"{paper.source}: {problem}"


def test_a_sweep_of_the_safety_mode_makes_one_case_per_mode(tmp_path):
    (tmp_path / "paper.toml").write_text((SCENARIOS / "paper.toml").read_text())
    path = tmp_path / "b.toml"
    path.write_text('name = "b"\nmodels = ["kinematic"]\nscenarios = ["paper.toml"]\n'
                    '[sweep]\n"control.safety" = ["none", "backup"]\n')  # fmt: skip
    cases = prepare_cases(load_batch(path))
    modes = [nav.scenario_from_dict(tomllib.loads(c.text), "c.toml").safety.mode for c in cases]
    assert sorted(modes) == ["backup", "none"]
