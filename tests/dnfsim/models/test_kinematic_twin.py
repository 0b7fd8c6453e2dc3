"""The kinematic rung on a case's set-up (:mod:`dnfsim.models.kinematic`): the twin is judged
by the set-up's finish line (the aircraft profile's capture settings, not the scenario's
defaults rebuilt) and its law sees through the sensors at the law's own rate."""

import numpy as np
import pytest

import nav
from dnfsim.models.kinematic import fly_kinematic
from fdm_bridge import load_profile
from fdm_bridge.setup import Setup
from nav.law import make_law
from tests.conftest import SCENARIOS


@pytest.fixture(scope="module")
def c172p():
    return load_profile("c172p")


@pytest.fixture(scope="module")
def approach() -> nav.Scenario:
    """A c172p approach without a capture radius of its own: the profile's decides."""
    s = nav.load_scenario(SCENARIOS / "c172p-approach.toml")
    tables = s.to_dict()
    for key in ("capture_radius", "heading_tolerance_deg", "gamma_tolerance_deg"):
        tables["flight"].pop(key, None)
    return nav.scenario_from_dict(tables | {"flight": tables["flight"] | {"duration": 20.0}})


def test_the_twin_is_judged_by_the_profiles_finish_line(approach, c172p):
    profile = c172p.with_overrides({"capture.radius": 7.5, "capture.heading_tolerance_deg": 25.0})
    setup = Setup.of(approach, profile)
    r = fly_kinematic(setup)
    assert r.model == "kinematic"  # its name in results and logs when none is given
    assert r.finish == setup.finish
    assert r.finish.capture_radius == 7.5 and round(np.degrees(r.finish.heading_tolerance)) == 25


@pytest.mark.parametrize("latency_s", [0.1, 0.2])  # multiples of the flight's guidance period
def test_the_twins_law_sees_the_state_its_latency_earlier(approach, c172p, latency_s):
    """With only a latency (no noise, no fixes) the command of sample i is the law's at the
    true state of sample i - k, k = latency x the law's rate (before that: sample 0's)."""
    late = approach.with_overrides(sensors={"latency_s": latency_s})
    k = round(latency_s * late.control.rate_hz)
    setup = Setup.of(late, c172p)
    r = fly_kinematic(setup)
    law = make_law(setup.law, late, None)
    for i in (0, k - 1, k, k + 10, 100, len(r.t) - 1):
        seen = r.state[max(i - k, 0)]
        assert np.array_equal(r.inputs[i], law(tuple(seen.tolist()))[0:4]), i
