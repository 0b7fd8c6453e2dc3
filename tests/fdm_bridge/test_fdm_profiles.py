"""Aircraft profiles: loading, strict validation, trimmed hands-off holds, determinism."""

import math
import re
import subprocess
import sys

import jsbsim
import numpy as np
import pytest

from fdm_bridge import (
    Aircraft,
    FlightModelError,
    GeoReference,
    InitialCondition,
    ProfileError,
    TrimError,
    list_profiles,
    load_profile,
)
from fdm_bridge.bundled import AIRCRAFT_DIR
from fdm_bridge.properties import check_properties

PROFILES = ("J3Cub", "c172p", "f16", "t6texan2")

# 60 s with references = trimmed condition. Measured worst deviations (all four profiles):
# altitude 0.04 m, airspeed 0.06 m/s, bank 0.14 deg, course 0.07 deg.
HOLD_S = 60.0
HOLD_ALTITUDE_M = 2.0
HOLD_AIRSPEED_MPS = 0.5
HOLD_BANK_RAD = math.radians(1.0)
HOLD_COURSE_RAD = math.radians(1.0)


def test_bundled_profiles_are_listed():
    assert set(PROFILES) <= set(list_profiles())


@pytest.mark.parametrize("name", PROFILES)
def test_profile_trims_and_holds_straight_and_level(name):
    profile = load_profile(name)
    assert profile.source == AIRCRAFT_DIR / f"{name}.toml"
    with Aircraft(profile) as aircraft:
        ref = GeoReference(h_m=profile.trim.altitude_m)
        s0 = aircraft.start(InitialCondition(ref=ref, course_rad=math.radians(30.0)))
        assert abs(s0.h_msl_m - profile.trim.altitude_m) < 0.01
        assert abs(math.remainder(s0.course_rad - math.radians(30.0), 2 * math.pi)) < 1e-3
        assert not s0.on_ground
        worst = np.zeros(4)
        for _ in range(round(HOLD_S)):
            aircraft.run(120)
            n, e, d, bank, gamma, course, airspeed = aircraft.state_vector()
            deviation = [
                abs(d - s0.p_ned_m[2]),
                abs(airspeed - s0.airspeed_mps),
                abs(bank),
                abs(math.remainder(course - s0.course_rad, 2 * math.pi)),
            ]
            worst = np.maximum(worst, deviation)
        print(f"{name}: worst altitude/airspeed/bank/course deviation {worst}")
        limits = [HOLD_ALTITUDE_M, HOLD_AIRSPEED_MPS, HOLD_BANK_RAD, HOLD_COURSE_RAD]
        assert np.all(worst < limits)
        s = aircraft.state()
        assert s.t_s == pytest.approx(HOLD_S)
        assert s.references.course_gain_enabled
        assert abs(math.hypot(n, e) - s0.airspeed_mps * HOLD_S) < 0.01 * s0.airspeed_mps * HOLD_S


def _run_manoeuvre(aircraft: Aircraft) -> np.ndarray:
    ref = GeoReference(h_m=aircraft.profile.trim.altitude_m)
    aircraft.start(InitialCondition(ref=ref, p_ned_m=(100.0, -50.0, -20.0), course_rad=1.0))
    aircraft.set_references(2.5, 0.05, 0.1, 58.0)
    aircraft.run(1200)
    s = aircraft.state()
    return np.concatenate([s.p_ned_m, s.euler_rad, s.v_ned_mps, s.pqr_rps, [s.t_s]])


def test_runs_are_bit_identical():
    """Two fresh aircraft flying the same start, and a restart of the first (which reloads
    its model): bit-identical states."""
    profile = load_profile("c172p")
    with Aircraft(profile) as first, Aircraft(profile) as second:
        a = _run_manoeuvre(first)
        b = _run_manoeuvre(second)
        restarted = _run_manoeuvre(first)
    assert np.array_equal(a, b)
    assert np.array_equal(restarted, a)


def test_unreachable_trim_raises_trim_error():
    with Aircraft(load_profile("c172p")) as aircraft:
        initial = InitialCondition(ref=GeoReference(h_m=1500.0), airspeed_mps=8.0)
        asked = r"trim at h = 1500 m, course 0\.0 deg, gamma 0\.0 deg, bank 0\.0 deg, true airspeed"
        with pytest.raises(TrimError, match=rf"c172p\.toml: {asked} 8\.0 m/s: failed") as info:
            aircraft.start(initial)
    assert "\n" not in str(info.value)


def test_jsbsim_trim_report_goes_into_the_error_not_to_stdout():
    script = (
        "from fdm_bridge import *\n"
        "with Aircraft(load_profile('c172p')) as a:\n"
        "    try:\n"
        "        a.start(InitialCondition(ref=GeoReference(h_m=1500.0), airspeed_mps=8.0))\n"
        "    except TrimError as err:\n"
        "        print('ERROR', err)\n"
    )
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         timeout=300).stdout  # fmt: skip
    lines = out.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("ERROR") and "trimmable" in lines[0], out


def test_missing_property_is_named():
    fdm = jsbsim.FGFDMExec(None)
    fdm.set_debug_level(0)
    fdm.load_model("c172p")
    with pytest.raises(FlightModelError, match="missing: dnf/ref/no-such-property$"):
        check_properties(fdm, ["velocities/vt-fps", "dnf/ref/no-such-property"], "c172p")
    assert not fdm.get_property_manager().hasNode("dnf/ref/no-such-property")


BASE = (AIRCRAFT_DIR / "c172p.toml").read_text(encoding="utf-8")


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (
            "max_bank_deg = 45.0",
            "max_bank_deg = 120.0",
            r": envelope\.max_bank_deg: must be in \(0, 90\), got 120$",
        ),
        (
            "bank_kp = 1.5",
            "bank_kp = 1.5\nbank_kpp = 2.0",
            r": gains\.bank_kpp: unknown key; did you mean bank_kp\? \(allowed: ",
        ),
        (
            "gear_down = true",
            'gear_down = "yes"',
            r': trim\.gear_down: expected true or false, got "yes"$',
        ),
        (
            "altitude_m = 1500.0",
            'altitude_m = "high"',
            r': trim\.altitude_m: expected a number, got "high"$',
        ),
        ("bank_ki = 0.2", "bank_ki = -0.2", r": gains\.bank_ki: must be >= 0, got -0\.2$"),
        ("max_throttle = 1.0", "", r": actuators\.max_throttle: missing$"),
        ('model = "c172p"', 'model = "c172p"\ncolour = "red"', r": colour: unknown key"),
        (
            'fcs_kind = "surfaces"',
            'fcs_kind = "magic"',
            r': fcs_kind: must be one of surfaces, fbw, got "magic"$',
        ),
        ("[envelope]", "[envelope\n", r": malformed TOML: "),
        (
            "turn_efficiency = 1.0",
            "turn_efficiency = 1.2",
            r": envelope\.turn_efficiency: must be in \(0, 1\], got 1\.2$",
        ),
        (
            "cruise_airspeed_mps = 55.0",
            "cruise_airspeed_mps = 80.0",
            r": envelope\.cruise_airspeed_mps: must lie between",
        ),
    ],
)
def test_malformed_profile_gives_one_line_error(tmp_path, old, new, message):
    assert old in BASE
    path = tmp_path / "edited.toml"
    path.write_text(BASE.replace(old, new, 1), encoding="utf-8")
    with pytest.raises(ProfileError) as info:
        load_profile(path)
    text = str(info.value)
    assert text.startswith(f"{path}:")
    assert re.search(message, text)
    assert "\n" not in text


def test_missing_table_is_named(tmp_path):
    path = tmp_path / "no_actuators.toml"
    path.write_text(BASE[: BASE.index("[actuators]")], encoding="utf-8")
    with pytest.raises(ProfileError, match=r"no_actuators\.toml: actuators: missing$"):
        load_profile(path)


def test_unknown_aircraft_lists_available_profiles():
    with pytest.raises(ProfileError, match="unknown aircraft 'b747': available profiles: ") as info:
        load_profile("b747")
    assert all(name in str(info.value) for name in PROFILES)


def test_missing_file_is_named(tmp_path):
    path = tmp_path / "absent.toml"
    with pytest.raises(ProfileError, match=f"^{re.escape(str(path))}: profile file not found$"):
        load_profile(path)


def test_unknown_jsbsim_model_is_named(tmp_path):
    path = tmp_path / "ghost.toml"
    path.write_text(BASE.replace('model = "c172p"', 'model = "ghost"', 1), encoding="utf-8")
    with pytest.raises(ProfileError, match=r'ghost\.toml: model: no JSBSim aircraft "ghost"'):
        load_profile(path)  # at load time, before any flight


def test_turn_efficiency_is_optional_and_one_without_it(tmp_path):
    line = next(s for s in BASE.splitlines() if s.startswith("turn_efficiency"))
    path = tmp_path / "older.toml"
    path.write_text(BASE.replace(line + "\n", "", 1), encoding="utf-8")
    assert load_profile(path).envelope.turn_efficiency == 1.0
    assert load_profile("f16").envelope.turn_efficiency == 0.78  # it slips in its turns
