"""Flights shared by the comparison's tests (session scope: flown once)."""

import pytest

import nav
from fdm_bridge import load_profile
from fdm_bridge.flight import fly
from tests.conftest import SCENARIOS, shared


@pytest.fixture(scope=shared)
def short_flight():
    """A real 3 s flight (61 samples, 0.05 s apart) whose arrays the tests below replace."""
    s = nav.load_scenario(SCENARIOS / "c172p-approach.toml").with_overrides(
        flight={"duration": 3.0}
    )
    return fly(s, load_profile("c172p"))


@pytest.fixture(scope=shared)
def c172p_approach():
    return fly(nav.load_scenario(SCENARIOS / "c172p-approach.toml"), load_profile("c172p"))
