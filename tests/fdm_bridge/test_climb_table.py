"""The climb table: its lookup against scipy's interpolation, its TOML round trip, the
profile file it is written into, and the bundled tables against independent JSBSim trims.
"""

import dataclasses
import math
import re

import jsbsim
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.interpolate import RegularGridInterpolator

from fdm_bridge import GeoReference, InitialCondition, ProfileError, TrimError, load_profile
from fdm_bridge.aircraft import KT_TO_MPS
from fdm_bridge.bundled import AIRCRAFT_DIR
from fdm_bridge.climb_table import ClimbTable, from_toml, remove_section, replace_section
from fdm_bridge.profile import profile_from_text
from fdm_bridge.trim import trim_start

pytestmark = pytest.mark.jsbsim  # flies JSBSim (`make test-fast` leaves it out)

PROFILES = ("J3Cub", "c172p", "f16", "t6texan2")
RNG = np.random.default_rng(11)
ALT = (500.0, 1500.0, 2500.0)
CAS = (30.0, 40.0, 55.0, 70.0)
BANK = tuple(math.radians(b) for b in (0.0, 15.0, 30.0, 45.0))
CLIMB = RNG.uniform(-0.1, 0.2, size=(3, 4, 4))
DESCENT = RNG.uniform(0.05, 0.3, size=(3, 4, 4))
TAS = np.outer([1.03, 1.08, 1.14], CAS)


def _table(**changes) -> ClimbTable:
    fields = dict(
        altitude_m=ALT,
        calibrated_airspeed_mps=CAS,
        bank_rad=BANK,
        max_climb_rad=tuple(map(tuple, map(lambda a: map(tuple, a), CLIMB))),
        max_descent_rad=tuple(map(tuple, map(lambda a: map(tuple, a), DESCENT))),
        true_airspeed_mps=tuple(map(tuple, TAS)),
        max_throttle=1.0,
        untrimmed=((0, 0, 3),),
        note="synthetic",
    )
    fields.update(changes)
    return ClimbTable(**fields)


TABLE = _table()
SCIPY = {
    name: RegularGridInterpolator((ALT, CAS, BANK), grid)
    for name, grid in (("climb", CLIMB), ("descent", DESCENT))
}


@given(st.floats(0.0, 1.0), st.floats(0.0, 1.0), st.floats(0.0, 1.0), st.sampled_from((1.0, -1.0)))
def test_lookup_is_trilinear_interpolation_symmetric_in_bank(fa, fs, fb, sign):
    h = ALT[0] + fa * (ALT[-1] - ALT[0])
    cas = CAS[0] + fs * (CAS[-1] - CAS[0])
    bank = BANK[0] + fb * (BANK[-1] - BANK[0])
    descent, climb = TABLE.limits(cas, sign * bank, h)
    assert climb == pytest.approx(float(SCIPY["climb"]((h, cas, bank))), abs=1e-12)
    assert descent == pytest.approx(float(SCIPY["descent"]((h, cas, bank))), abs=1e-12)


def test_lookup_is_clamped_outside_the_grid():
    inside = TABLE.limits(CAS[-1], BANK[-1], ALT[-1])
    assert TABLE.limits(CAS[-1] + 50.0, math.radians(80.0), ALT[-1] + 9000.0) == inside
    assert TABLE.limits(1.0, 0.0, -300.0) == TABLE.limits(CAS[0], 0.0, ALT[0])
    assert TABLE.altitude_band_m == (ALT[0], ALT[-1])
    assert TABLE.airspeed_band_mps == (CAS[0], CAS[-1])


def test_single_point_axes():
    one = _table(
        altitude_m=(1000.0,),
        bank_rad=(0.0,),
        max_climb_rad=((((0.1,),) * 4),),
        max_descent_rad=((((0.2,),) * 4),),
        true_airspeed_mps=(tuple(TAS[0]),),
        untrimmed=(),
    )
    assert one.limits(45.0, 0.7, 4000.0) == pytest.approx((0.2, 0.1))


def test_excess_power_and_the_speed_of_a_climb():
    h, bank = 1500.0, math.radians(20.0)
    climb = TABLE.max_climb_rad_at(47.0, bank, h)
    tas = TABLE.true_airspeed_at(47.0, h)
    assert tas == pytest.approx(47.0 * 1.08)
    assert TABLE.specific_excess_power_mps(47.0, bank, h) == pytest.approx(tas * math.sin(climb))
    gamma = TABLE.max_climb_rad_at(62.0, bank, h)
    found = TABLE.airspeed_for_climb(gamma, bank, h)
    assert found is not None and TABLE.max_climb_rad_at(found, bank, h) >= gamma - 1e-9
    assert TABLE.airspeed_for_climb(1.0, bank, h) is None  # 57 deg: nowhere


def test_toml_round_trip_keeps_the_table_to_six_digits():
    import tomllib

    text = TABLE.to_toml()
    back = from_toml(tomllib.loads(text)["climb_table"], "here")
    assert back.untrimmed == TABLE.untrimmed and back.note == TABLE.note
    np.testing.assert_allclose(back.max_climb_rad, TABLE.max_climb_rad, rtol=1e-5, atol=1e-7)
    np.testing.assert_allclose(back.max_descent_rad, TABLE.max_descent_rad, rtol=1e-5, atol=1e-7)
    np.testing.assert_allclose(back.bank_rad, TABLE.bank_rad, rtol=1e-5)
    np.testing.assert_allclose(back.true_airspeed_mps, TABLE.true_airspeed_mps, rtol=1e-5)
    unnoted = _table(note="")  # the field's default: a table measured without a note
    assert from_toml(tomllib.loads(unnoted.to_toml())["climb_table"], "here").note == ""


def test_section_replaced_in_place_every_other_line_kept():
    base = (AIRCRAFT_DIR / "c172p.toml").read_text(encoding="utf-8")
    bare = remove_section(base)
    assert "[climb_table]" not in bare and "[autopilot]" in bare
    written = replace_section(bare, TABLE.to_toml())
    again = replace_section(written, _table(note="second").to_toml())
    for text in (written, again):
        profile = profile_from_text(text, AIRCRAFT_DIR / "c172p.toml")
        assert profile.climb_table is not None
        kept = [line for line in bare.splitlines() if line.strip()]
        assert all(line in text.splitlines() for line in kept)  # comments included
    assert again.count("[climb_table]") == 1 and 'note = "second"' in again


def test_the_section_ends_at_the_next_table_whatever_its_comments_hold():
    """Removed: the file before it is kept as it was (a leading blank line too) and ends in
    one newline; a comment in the section holding a ``[`` and a second ``#`` does not hide
    the next table's header."""
    head = "\n# a profile\nname = 'x'\n\n"
    section = "[climb_table]\nnote = 'n'  # rows: [altitude # airspeed\nx = [1,\n  2]\n\n"
    assert remove_section(head + section) == head.rstrip("\n") + "\n"
    text = head + section + "[autopilot]\nkind = 'tecs'\n"
    assert replace_section(text, "[climb_table]\ny = 2\n") == (
        head + "[climb_table]\ny = 2\n\n[autopilot]\nkind = 'tecs'\n"
    )


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (
            "bank_deg = [",
            "bank_deg = [-5, ",
            r": climb_table\.bank_deg: must lie in \[0, 90\), got \[-5, ",
        ),
        (
            "bank_deg = [0, ",
            "bank_deg = [0, 0, ",
            r": climb_table\.bank_deg: must be finite and strictly increasing, got \[0, 0, ",
        ),
        ("note = ", "x = 1\nnote = ", r": climb_table\.x: unknown key \(allowed: "),
        (
            "untrimmed = [",
            "untrimmed = [[99, 0, 0], ",
            r": climb_table\.untrimmed: expected an array of \[altitude, airspeed, bank\] indices, "
            r"got \[\[99, 0, 0\]",
        ),
    ],
)
def test_malformed_table_gives_one_line_error(old, new, message):
    text = replace_section(
        remove_section((AIRCRAFT_DIR / "c172p.toml").read_text(encoding="utf-8")), TABLE.to_toml()
    )
    assert old in text
    with pytest.raises(ProfileError) as info:
        profile_from_text(text.replace(old, new, 1), AIRCRAFT_DIR / "bad.toml")
    assert re.search(message, str(info.value)) and "\n" not in str(info.value)


def test_wrong_grid_shape_is_named():
    text = TABLE.to_toml().replace("altitude_m = [500, 1500, 2500]", "altitude_m = [500, 1500]")
    import tomllib

    with pytest.raises(ProfileError, match=r"max_climb_deg: must have 2 entries, got 3"):
        from_toml(tomllib.loads(text)["climb_table"], "f")


# -- the bundled tables --------------------------------------------------------------
@pytest.mark.parametrize("name", PROFILES)
def test_bundled_profile_has_a_table_covering_its_trim_point(name):
    profile = load_profile(name)
    table = profile.climb_table
    assert table is not None
    low, high = table.altitude_band_m
    assert low <= profile.trim.altitude_m <= high
    assert table.max_throttle == profile.actuators.max_throttle
    cas = profile.trim.calibrated_airspeed_kts * KT_TO_MPS
    descent, climb = table.limits(cas, 0.0, profile.trim.altitude_m)
    assert 0.0 < climb < math.radians(45.0) and 0.0 < descent < math.radians(45.0)
    # more bank, less climb (more drag), at every point flown (the f16's climbs of 30 deg
    # and more in a turn are measured to about 1.5 deg)
    tolerance = math.radians(2.0 if name == "f16" else 0.3)
    unheld = set(table.untrimmed)
    for a, s, b in np.ndindex(np.shape(table.max_climb_rad)):
        if b and not {(a, s, 0), (a, s, b)} & unheld:
            assert table.max_climb_rad[a][s][b] <= table.max_climb_rad[a][s][0] + tolerance


def _trimmed_throttle(profile, h_m, cas_mps, bank_rad, gamma_rad) -> float | None:
    """The throttle JSBSim's own trim finds on a fresh stock model, None if it fails."""
    fdm = jsbsim.FGFDMExec(None)
    fdm.set_debug_level(0)
    fdm.load_model(profile.model)
    fdm.set_dt(1.0 / 120.0)
    at = dataclasses.replace(
        profile,
        trim=dataclasses.replace(profile.trim, calibrated_airspeed_kts=cas_mps / KT_TO_MPS),
    )
    initial = InitialCondition(ref=GeoReference(h_m=h_m), gamma_rad=gamma_rad, bank_rad=bank_rad)
    try:
        trim_start(fdm, at, initial)
    except TrimError:
        return None
    return fdm["fcs/throttle-cmd-norm"]


INSIDE_RAD = math.radians(0.5)  # below the table's climb: JSBSim trims it inside the throttle
OUTSIDE_RAD = math.radians(1.0)  # above: JSBSim cannot, or needs more than max_throttle
MIN_TRIMS = 3


@pytest.mark.parametrize("name", PROFILES)
def test_table_climb_against_independent_trims(name):
    """JSBSim's own trim (a fresh stock model, throttle free in [0, 1]) at the grid
    altitude nearest the trim point, inner airspeeds, 0 and 30 deg of bank: just inside the
    table's climb it needs less than max_throttle (and not much less: the limit is there),
    just outside it fails or needs more. JSBSim's trim also fails at some points well
    inside the limits (it does not converge): those are skipped, a minimum is required."""
    profile = load_profile(name)
    table = profile.climb_table
    top = profile.actuators.max_throttle
    a = min(
        range(len(table.altitude_m)),
        key=lambda i: abs(table.altitude_m[i] - profile.trim.altitude_m),
    )
    h = table.altitude_m[a]
    inside = 0
    for s in range(1, len(table.calibrated_airspeed_mps) - 1):
        cas = table.calibrated_airspeed_mps[s]
        for b in (0, 2):
            if (a, s, b) in table.untrimmed:
                continue
            bank = table.bank_rad[b]
            climb = table.max_climb_rad[a][s][b]
            below = _trimmed_throttle(profile, h, cas, bank, climb - INSIDE_RAD)
            above = _trimmed_throttle(profile, h, cas, bank, climb + OUTSIDE_RAD)
            where = f"{h:g} m, {cas:.1f} m/s, bank {math.degrees(bank):.0f}: "
            if below is not None:
                inside += 1
                assert 0.85 * top <= below <= top + 1e-3, where + f"throttle {below:.3f} inside"
            assert above is None or above > top, where + f"throttle {above:.3f} outside"
    assert inside >= MIN_TRIMS
