"""The profile's writers: a profile re-written with overrides (what batch sweeps and
``dnfsim climb-table`` do) reads back equal, and the ``[climb_table]`` section that ``dnfsim
envelope`` writes reads back as written (a fixed point after its one rounding to six
significant digits, tested with hypothesis)."""

import dataclasses
import math
import tomllib

import pytest
from hypothesis import given
from hypothesis import strategies as st

from fdm_bridge import ProfileError, list_profiles, load_profile
from fdm_bridge.climb_table import ClimbTable, from_toml, replace_section
from fdm_bridge.profile import profile_from_text


@pytest.mark.parametrize("name", list_profiles())
def test_a_rewritten_profile_reads_back_equal(name):
    profile = load_profile(name)
    again = profile.with_overrides({})
    assert dataclasses.replace(again, text=profile.text) == profile
    gains = profile.with_overrides({"gains.bank_kp": 1.25, "envelope.max_bank_deg": 33.0})
    assert gains.gains.bank_kp == 1.25 and gains.envelope.max_bank_rad == math.radians(33.0)
    assert dataclasses.replace(gains.with_overrides({}), text=gains.text) == gains


def test_an_override_out_of_bounds_names_the_dotted_key():
    with pytest.raises(ProfileError, match=r"c172p\.toml: envelope\.max_bank_deg: must be in "
                       r"\(0, 90\), got 95$"):  # fmt: skip
        load_profile("c172p").with_overrides({"envelope.max_bank_deg": 95})


def increasing(n: int, lo: float, hi: float) -> st.SearchStrategy[tuple[float, ...]]:
    return st.lists(st.floats(lo, hi), min_size=n, max_size=n, unique=True).map(
        lambda xs: tuple(sorted(xs))
    )


@st.composite
def climb_tables(draw) -> ClimbTable:
    na, ns, nb = (draw(st.integers(1, 3)) for _ in range(3))
    angle = st.floats(-0.5, 0.5)
    grid = st.lists(
        st.lists(st.lists(angle, min_size=nb, max_size=nb), min_size=ns, max_size=ns),
        min_size=na,
        max_size=na,
    )
    tas = st.lists(st.lists(st.floats(10.0, 300.0), min_size=ns, max_size=ns), min_size=na,
                   max_size=na)  # fmt: skip

    def nested(g):
        return tuple(nested(x) for x in g) if isinstance(g, list) else g

    return ClimbTable(
        altitude_m=draw(increasing(na, 0.0, 10000.0)),
        calibrated_airspeed_mps=draw(increasing(ns, 10.0, 300.0)),
        bank_rad=draw(increasing(nb, 0.0, 1.5)),
        max_climb_rad=nested(draw(grid)),
        max_descent_rad=nested(draw(grid)),
        true_airspeed_mps=nested(draw(tas)),
        max_throttle=draw(st.floats(0.01, 1.0)),
        untrimmed=tuple(draw(st.lists(st.tuples(st.integers(0, na - 1), st.integers(0, ns - 1),
                                                 st.integers(0, nb - 1)), max_size=3))),
        note=draw(st.text()),
    )  # fmt: skip


def read(text: str) -> ClimbTable:
    return from_toml(tomllib.loads(text)["climb_table"], "t.toml")


@given(climb_tables())
def test_the_climb_table_reads_back_as_written(table):
    try:
        once = read(table.to_toml())
    except ProfileError:  # six digits can merge two close grid points: an error, not a loss
        return
    assert read(once.to_toml()) == once
    assert once.to_toml() == read(once.to_toml()).to_toml()


def test_a_written_climb_table_is_part_of_the_profile():
    profile = load_profile("c172p")
    assert profile.climb_table is not None
    text = replace_section(profile.text, profile.climb_table.to_toml())
    again = profile_from_text(text, profile.source)
    assert again.climb_table == profile.climb_table
