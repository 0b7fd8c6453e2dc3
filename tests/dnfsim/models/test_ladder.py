"""The assumption ladder: each rung's closed forms, the identified reduced model against
JSBSim, determinism, the ladder summary, and laws of the user's own through every rung."""

import dataclasses
import math
import subprocess
import sys

import numpy as np
import orjson
import pytest

import nav
from dnfsim.ladder.identify import identify, simulate_all
from dnfsim.log.export import export_csv
from dnfsim.log.reader import load_run
from dnfsim.models import RUNGS
from dnfsim.models.envelope import EnvelopeVehicle, fly_envelope, helix_step
from dnfsim.models.reduced import (
    ReducedLimits,
    ReducedVehicle,
    fly_reduced,
    reduced_limits,
)
from dnfsim.runner import run_case
from fdm_bridge import load_profile
from fdm_bridge.atmosphere import density_ratio
from fdm_bridge.guidance import G0_MPS2, Reference
from fdm_bridge.setup import Setup, vehicle_limits
from fdm_bridge.step_responses import fly_step_responses
from nav.law import LawOutput, checked_law, make_law
from tests.conftest import ROOT, SCENARIOS
from tests.dnfsim.models.test_energy import PARAMS

pytestmark = pytest.mark.jsbsim  # flies JSBSim (`make test-fast` leaves it out)


@pytest.fixture(scope="module")
def c172p():
    return load_profile("c172p")


@pytest.fixture(scope="module")
def identified(c172p):
    """The c172p identified afresh in this test session (its cache is empty at the start:
    tests/conftest.py; whichever test needs it first identifies it, on any worker) and the
    manoeuvres it was identified on (flown again when another test identified it: the same
    flight, JSBSim is deterministic)."""
    result, flown = identify(c172p)
    return result, (fly_step_responses(c172p, result.autopilot) if flown is None
                    else flown.responses)  # fmt: skip


def _ref(gamma=0.0, bank=0.0, airspeed=50.0, rate=0.0):
    return Reference(0.0, gamma, bank, airspeed, rate, False, False, False, False, False)


def test_envelope_rung_flies_lines_and_turns_exactly():
    """Straight flight: the line; a constant-rate turn in still air: the exact helix, one
    full circle of radius V cos(gamma) / psi_dot returns to the start."""
    v = EnvelopeVehicle([0.0, 0.0, -100.0], 0.3, 0.0, 50.0, 0.0)
    gamma = math.radians(3.0)
    for _ in range(20):
        v.advance(_ref(gamma=gamma, airspeed=60.0), 0.05, (0.0, 0.0, 0.0), 1000.0)
    np.testing.assert_allclose(
        v.p_ned_m,
        [
            60 * math.cos(gamma) * math.cos(0.3),
            60 * math.cos(gamma) * math.sin(0.3),
            -100.0 - 60 * math.sin(gamma),
        ],
        rtol=1e-12,
    )
    steps = 1257
    rate = 2 * math.pi / (steps * 0.05)
    turn = EnvelopeVehicle([0.0, 0.0, 0.0], 0.0, 0.0, 50.0, 0.0)
    for _ in range(steps):
        turn.advance(_ref(airspeed=50.0, rate=rate), 0.05, (0.0, 0.0, 0.0), 1000.0)
    assert math.hypot(turn.p_ned_m[0], turn.p_ned_m[1]) < 1e-9 * 500  # back at the start
    p, heading = helix_step([0.0, 0.0, 0.0], 0.0, 0.0, 50.0, rate, math.pi / 2 / rate)
    assert p == pytest.approx([50 / rate, 50 / rate, 0.0]) and heading == pytest.approx(math.pi / 2)
    # in wind the air-relative helix drifts with the air mass
    drift = EnvelopeVehicle([0.0, 0.0, 0.0], 0.0, 0.0, 50.0, 0.0)
    for _ in range(steps):
        drift.advance(_ref(airspeed=50.0, rate=rate * 50.0 / 55.0), 0.05, (5.0, 0.0, 0.0), 1e3)
    assert drift.p_ned_m[2] == pytest.approx(0.0, abs=1e-9)


def _params(**kw):
    return dataclasses.replace(PARAMS, **kw)


def test_reduced_rung_step_responses_follow_its_parameters():
    """A small bank step: the second-order response of (omega, zeta) (settles, overshoot
    exp(-pi zeta / sqrt(1 - zeta^2)) without the lead); the heading turns at g tan(bank) /
    V; a gamma step: first order after the slew; an airspeed step beyond the excess power:
    the energy equation (T_max - D) / m (tests/dnfsim/models/test_energy.py: the rest)."""
    p = _params(roll_rate_max_rps=10.0, bank_omega_rps=1.5, bank_zeta=0.7, bank_lead=0.0,
                gamma_tau_s=0.5, gamma_rate_max_rps=0.1, load_tau_s=0.05)  # fmt: skip
    limits = ReducedLimits(lambda cas, bank, h: (0.3, 0.3), p.energy, -1.0, 3.0, 0.3)
    v = ReducedVehicle(p, limits, [0.0, 0.0, 0.0], 0.0, 0.0, 50.0, 0.0)
    peak, dt = 0.0, 0.05
    bank = math.radians(5.0)
    for _ in range(400):
        v.advance(_ref(bank=bank, airspeed=50.0), dt, (0.0, 0.0, 0.0), 1000.0)
        peak = max(peak, v.bank)
    overshoot = math.exp(-math.pi * 0.7 / math.sqrt(1 - 0.49))
    assert peak / bank - 1.0 == pytest.approx(overshoot, abs=0.01)
    assert v.bank == pytest.approx(bank, rel=1e-6)
    before = v.heading
    v.advance(_ref(bank=bank, airspeed=50.0), dt, (0.0, 0.0, 0.0), 1000.0)
    assert (v.heading - before) / dt == pytest.approx(G0_MPS2 * math.tan(bank) / 50.0, rel=1e-3)
    g = ReducedVehicle(p, limits, [0.0, 0.0, 0.0], 0.0, 0.0, 50.0, 0.0)
    for _ in range(200):
        g.advance(_ref(gamma=0.05, airspeed=50.0), dt, (0.0, 0.0, 0.0), 1000.0)
    assert g.gamma_air == pytest.approx(0.05, rel=1e-6) and not g.saturated
    s = ReducedVehicle(p, limits, [0.0, 0.0, 0.0], 0.0, 0.0, 50.0, 0.0)
    s.advance(_ref(gamma=0.0, airspeed=80.0), dt, (0.0, 0.0, 0.0), 1000.0)
    assert s.saturated and s.throttle == pytest.approx(p.energy.throttle_max, abs=1e-4)
    sigma = density_ratio(1000.0)
    q = p.energy.dynamic_pressure(50.0, sigma)
    excess = p.energy.thrust(1.0, 50.0, sigma) - p.energy.drag(1.0, q)
    assert (s.airspeed - 50.0) / dt == pytest.approx(excess / p.energy.mass_kg, rel=0.01)


def test_the_roll_lag_delays_the_roll_in_not_where_it_settles():
    """``roll_lag_s``: the roll acceleration lags the loop's demand (first order), so a bank
    step starts slower and overshoots more, and settles at the same bank; a lag shorter
    than a substep is the second-order loop itself."""
    p = _params(roll_rate_max_rps=10.0, bank_omega_rps=1.5, bank_zeta=0.7, bank_lead=0.0)
    limits = ReducedLimits(lambda cas, bank, h: (0.3, 0.3), p.energy, -1.0, 3.0, 0.3)
    bank, dt = math.radians(5.0), 0.05

    def fly(params, seconds):
        v = ReducedVehicle(params, limits, [0.0, 0.0, 0.0], 0.0, 0.0, 50.0, 0.0)
        banks = []
        for _ in range(round(seconds / dt)):
            v.advance(_ref(bank=bank, airspeed=50.0), dt, (0.0, 0.0, 0.0), 1000.0)
            banks.append(v.bank)
        return np.array(banks)

    plain, lagged = fly(p, 20.0), fly(dataclasses.replace(p, roll_lag_s=0.3), 20.0)
    assert lagged[4] < 0.8 * plain[4]  # 0.25 s in: the lagged roll is behind
    assert lagged.max() > plain.max()  # the extra lag costs damping
    assert lagged[-1] == pytest.approx(bank, rel=1e-3) and plain[-1] == pytest.approx(
        bank, rel=1e-6
    )
    np.testing.assert_array_equal(fly(dataclasses.replace(p, roll_lag_s=1e-3), 2.0), plain[:40])


def test_identification_reproduces_the_jsbsim_step_responses(identified):
    """The c172p's bank and gamma steps: the fitted model within the stated residuals
    (measured on the classic loop: bank 2.5 deg RMS over +-30 deg steps, gamma 0.27 deg
    over +-3 deg steps, airspeed 0.51 m/s over +-5 m/s steps)."""
    result, responses = identified
    res = result.residuals
    assert res["bank"]["bank_deg"] < 3.5
    assert res["gamma"]["gamma_deg"] < 0.5
    assert res["airspeed"]["airspeed_mps"] < 1.0
    assert res["climb"]["gamma_deg"] < 1.0
    assert res["bank_sweep"]["bank_deg"] < 2.5  # measured 1.7: the ramps guidance asks
    assert res["trims"]["cd"] < 0.005 and res["trims"]["thrust_n"] < 100.0  # 0.0035, 43 N
    p = result.params
    assert 0.5 < p.bank_omega_rps < 5 and 0.3 < p.bank_zeta < 1.5 and 0.0 < p.bank_lead < 2.0
    # the figure's curves are the model on the manoeuvres that were flown
    model = simulate_all(p, responses, reduced_limits(load_profile("c172p"), result.autopilot, p))
    bank = responses["bank"]
    assert math.degrees(np.sqrt(np.mean((model["bank"][:, 0] - bank.bank) ** 2))) == (
        pytest.approx(res["bank"]["bank_deg"])
    )
    # cached: the second call reads it back
    again, flown = identify(load_profile("c172p"))
    assert flown is None and again == result


def _straight_law(scenario, vehicle):
    """Keeps what it has: the law off (straight and level at the current course)."""
    return lambda n: LawOutput(vehicle.cruise_speed, 0.0, 0.0, n[5])


def test_reduced_rung_with_the_law_off_flies_straight_and_trimmed(c172p, identified):
    s = nav.load_scenario(SCENARIOS / "c172p-approach.toml").with_overrides(
        start={"attitude_deg": [0.0, 0.0, 90.0]}, flight={"duration": 30.0}
    )
    mpu = c172p.metres_per_unit
    law = checked_law(
        _straight_law(s, vehicle_limits(c172p, mpu)),
        "straight",
        (1, 1, 1),
        s.target_ned,
        s.target_azimuth,
    )
    flight = fly_reduced(Setup.of(s, c172p), law, identified[0].params, identified[0].autopilot)
    assert flight.status == "timeout"
    np.testing.assert_allclose(flight.course_rad, math.pi / 2, atol=1e-9)
    np.testing.assert_allclose(flight.gamma_rad, 0.0, atol=1e-9)
    np.testing.assert_allclose(flight.euler_rad[:, 0], 0.0, atol=1e-12)
    north = flight.p_ned_m[:, 0]
    np.testing.assert_allclose(north, north[0], atol=1e-6)


def test_rungs_are_deterministic_and_the_same_law_flies_every_rung(c172p, identified):
    s = nav.load_scenario(SCENARIOS / "c172p-approach.toml")
    law = make_law("dnf", s, vehicle_limits(c172p, c172p.metres_per_unit))
    a, b = fly_envelope(Setup.of(s, c172p), law), fly_envelope(Setup.of(s, c172p), law)
    assert np.array_equal(a.p_ned_m, b.p_ned_m) and a.summary() == b.summary()
    r1 = fly_reduced(Setup.of(s, c172p), law, identified[0].params, identified[0].autopilot)
    r2 = fly_reduced(Setup.of(s, c172p), law, identified[0].params, identified[0].autopilot)
    assert np.array_equal(r1.p_ned_m, r2.p_ned_m)
    assert a.model == "envelope:c172p" and r1.model == "reduced:c172p"
    assert a.status == r1.status == "arrived"


def test_the_kinematic_twin_sees_through_the_scenarios_sensors(c172p):
    """With noisy sensors the twin's law (and the envelope rung's) sees the noise: its path
    moves, the same for the same seed; without, it flies the noise-free path."""
    from dnfsim.models.kinematic import fly_kinematic

    s = nav.load_scenario(SCENARIOS / "c172p-approach.toml").with_overrides(
        flight={"duration": 20.0}
    )
    noisy = s.with_overrides(sensors={"position_sigma_m": 20.0, "course_sigma_deg": 2.0})
    clean = fly_kinematic(Setup.of(s, c172p)).n[:, :3]
    a, b = (fly_kinematic(Setup.of(noisy, c172p)).n[:, :3] for _ in range(2))
    assert np.array_equal(a, b) and a.shape == clean.shape
    assert np.abs(a - clean).max() > 1e-3
    clean, noisy = (fly_envelope(Setup.of(x, c172p), Setup.of(x, c172p).make_law()).p_ned_m
                    for x in (s, noisy))  # fmt: skip
    assert np.abs(noisy - clean).max() > 1.0  # m


def test_ladder_summary_structure(tmp_path, identified):
    s = nav.load_scenario(SCENARIOS / "c172p-approach.toml")
    summary = run_case(s, "jsbsim:c172p", tmp_path, log=False, figures=True, ladder=True)
    ladder = summary["ladder"]
    assert [r["model"].split(":")[0] for r in ladder] == list(RUNGS)
    keys = {
        "model",
        "status",
        "detail",
        "t_end",
        "heading_error_at_capture_deg",
        "translation_time",
        "vs_jsbsim",
        "vs_previous",
    }
    for i, row in enumerate(ladder):
        assert set(row) == keys
        assert set(row["vs_jsbsim"]) == {
            "cross_track_max",
            "cross_track_rms",
            "cross_track_max_m",
            "cross_track_rms_m",
        }
        assert (row["vs_previous"] is None) == (i == 0)
    assert ladder[-1]["vs_jsbsim"]["cross_track_max"] == 0.0
    assert ladder[-1]["status"] == summary["jsbsim"]["status"]
    assert summary["envelope"]["model"] == "envelope:c172p"
    # the point masses predict the flight far better than the paper's model
    assert (
        ladder[1]["vs_jsbsim"]["cross_track_rms"] < 0.2 * ladder[0]["vs_jsbsim"]["cross_track_rms"]
    )
    for name in ("ladder.png", "ladder_waterfall.png"):
        assert (tmp_path / name).stat().st_size > 0


def test_ladder_rows_of_rungs_that_never_capture(tmp_path, identified):
    """10 s of c172p-approach: no model reaches the sphere; every row says so (no heading
    error at a capture) and carries its rung's own translation times."""
    s = nav.load_scenario(SCENARIOS / "c172p-approach.toml").with_overrides(
        flight={"duration": 10.0}
    )
    summary = run_case(s, "jsbsim:c172p", tmp_path, log=False, ladder=True)
    ladder = summary["ladder"]
    assert [row["status"] for row in ladder] == ["timeout"] * len(RUNGS)
    assert all(row["heading_error_at_capture_deg"] is None for row in ladder)
    for row, kind in zip(ladder[1:], RUNGS[1:], strict=True):
        assert row["translation_time"] == summary[kind]["translation_time"]
        assert row["translation_time"]["speed_clipped"] > 0  # the approach asks for too much


def test_a_ladder_run_logs_every_model_in_one_file(tmp_path, c172p, identified):
    """In wind: the twin, its drifting copy and the three rungs in one run.mcap, each rung
    rebuilt from the log equal to a fresh flight of it (the ladder drawn again from it)."""
    s = nav.load_scenario(SCENARIOS / "c172p-approach.toml").with_overrides(
        environment={"wind_speed_mps": 5.0, "wind_from_deg": 270.0}, flight={"duration": 60.0}
    )
    summary = run_case(s, "jsbsim:c172p", tmp_path, log=True, figures=False, ladder=True)
    run = load_run(tmp_path / "run.mcap")
    assert set(run.results) == {"kinematic", "kinematic-drift", *RUNGS[1:]}
    mpu = c172p.metres_per_unit
    envelope = fly_envelope(Setup.of(s, c172p), make_law("dnf", s, vehicle_limits(c172p, mpu)))
    logged = run.results["envelope"]
    assert logged.status == envelope.status == summary["envelope"]["status"]
    np.testing.assert_allclose(logged.p_ned_m, envelope.p_ned_m, rtol=0, atol=1e-9)
    assert np.isnan(logged.alpha_rad).all()  # what a point mass does not model: null
    assert run.results["jsbsim"].status == summary["jsbsim"]["status"]
    assert run.results["kinematic-drift"].status == summary["kinematic_drift"]["status"]
    out = _cli("plot", tmp_path / "run.mcap", "--out", tmp_path / "again")
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "again" / "ladder.png").stat().st_size > 0
    # the CSV export: units in the headers, latitude in degrees everywhere, time order
    files = {p.name: p for p in export_csv(tmp_path / "run.mcap", tmp_path / "csv")}
    state = np.genfromtxt(files["jsbsim_state.csv"], delimiter=",", names=True)
    fix = np.genfromtxt(files["jsbsim_location.csv"], delimiter=",", names=True,
                        usecols=(0, 4), dtype=float)  # fmt: skip
    assert "lat [deg]" in files["jsbsim_state.csv"].read_text().splitlines()[0]
    np.testing.assert_allclose(state["lat_deg"], fix["latitude_deg"], rtol=0, atol=1e-9)
    with files["events.csv"].open() as f:
        times = [float(line.split(",")[0]) for line in list(f)[1:]]
    assert times == sorted(times) and len(times) > 5


def _cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "dnfsim.cli", *map(str, args)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )


def test_a_custom_law_end_to_end(tmp_path):
    """The README's ten-line law through the CLI, the ladder included."""
    p = _cli(
        "run",
        SCENARIOS / "c172p-approach.toml",
        "--law",
        "examples/gate_law.py:make",
        "--ladder",
        "--out",
        tmp_path,
        "--quiet",
    )
    assert p.returncode == 0, p.stderr
    s = orjson.loads((tmp_path / "summary.json").read_bytes())
    assert s["jsbsim"]["law"] == "examples/gate_law.py:make"
    assert len(s["ladder"]) == 4
    assert s["jsbsim"]["status"] in ("arrived", "captured")


BAD_LAWS = {
    "raises": (
        "def make(s, v):\n    def law(n):\n        raise ZeroDivisionError('boom')\n"
        "    return law\n",
        "raised at n = [-120.0, 40.0, 0.0, 0.0, 0.0, 0.0]: ZeroDivisionError: boom",
    ),
    "nan": (
        "def make(s, v):\n    return lambda n: (float('nan'), 0.0, 0.0, 0.0)\n",
        "returned a non-finite command (nan, 0.0, 0.0, 0.0)",
    ),
    "shape": (
        "def make(s, v):\n    return lambda n: (1.0, 2.0)\n",
        "returned (1.0, 2.0): expected (u, phi1_d, phi2_d, phi3_d)",
    ),
    "command": (  # a nav.control.Command is taken as it is, once its numbers are checked:
        # the speed, the rates and the attitude the models take (here the course: the last)
        "from nav.control import Command\n"
        "def make(s, v):\n    return lambda n: Command(*[0.0] * 6, float('nan'), *[0.0] * 7)\n",
        "returned a non-finite command (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, nan)",
    ),
    "strings": ("def make(s, v):\n    return lambda n: ('fast', 0.0, 0.0, 0.0)\n", "not numbers"),
    "factory": (
        "def make(s, v):\n    raise KeyError('gain')\n",
        "making the law failed: KeyError: 'gain'",
    ),
    "not a law": ("def make(s, v):\n    return 3\n", "returned 3, not a law"),
    "import": ("import not_a_module\n", "importing"),
}


@pytest.mark.parametrize("case", sorted(BAD_LAWS))
def test_bad_laws_are_one_line_errors_and_the_log_is_finished(tmp_path, case):
    from dnfsim.log.reader import load_run

    code, message = BAD_LAWS[case]
    law = tmp_path / "law.py"
    law.write_text(code)
    out = tmp_path / "out"
    p = _cli("run", SCENARIOS / "c172p-approach.toml", "--law", f"{law}:make", "--out", out)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in p.stderr
    assert lines[0].startswith(f"dnfsim: error: law {law}:make: ") and message in lines[0]
    if (out / "run.mcap").exists():  # the law failed during the run: the log is closed
        assert load_run(out / "run.mcap").complete


def test_law_names_from_files_are_built_in_only(tmp_path):
    """A scenario file names built-in laws only: nothing in an input file is executed."""
    text = (
        (SCENARIOS / "paper.toml")
        .read_text()
        .replace('bank_law = "faded"', 'bank_law = "faded"\nlaw = "examples/gate_law.py:make"')
    )
    path = tmp_path / "s.toml"
    path.write_text(text)
    with pytest.raises(nav.ScenarioError, match="only with --law on the command line"):
        nav.load_scenario(path)
    assert (
        nav.load_scenario(SCENARIOS / "paper.toml")
        .with_overrides(control={"law": "pure-pursuit"})
        .law
        == "pure-pursuit"
    )


def test_pure_pursuit_flies_straight_at_the_target():
    s = nav.load_scenario(SCENARIOS / "paper.toml").with_overrides(
        obstacles=[], control={"law": "pure-pursuit"}
    )
    law = make_law("pure-pursuit", s)
    cmd = law((-90.0, 90.0, 30.0, 0.0, 0.0, 0.0))
    assert cmd.u == s.control.u_max and cmd.phi1_d == 0.0
    assert cmd.phi3_d == pytest.approx(math.atan2(-90.0, 90.0))
    assert cmd.phi2_d == pytest.approx(math.atan2(30.0, math.hypot(90.0, 90.0)))
    r = nav.simulate(s, law=law)
    assert r.status in ("arrived", "captured") and r.summary()["capture"]["t"] < 10.0
