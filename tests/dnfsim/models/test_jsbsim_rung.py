"""The JSBSim rung (:mod:`dnfsim.models.jsbsim`): a failure of the flight model inside a
run names the scenario and the aircraft, and the samples taken before it are kept; the rung
flies the law and the set-up it is handed."""

import dataclasses

import numpy as np
import pytest

import nav
from dnfsim.models.jsbsim import fly_jsbsim
from fdm_bridge import FlightModelError, load_profile
from fdm_bridge.setup import Setup
from nav.law import make_law
from tests.conftest import SCENARIOS

pytestmark = pytest.mark.jsbsim


def test_a_flight_model_failure_names_the_scenario_and_the_aircraft():
    """The failure is injected where a flight hands its samples on (the observer, the
    log's hook), after two simulated seconds of a real JSBSim flight."""
    s = nav.load_scenario(SCENARIOS / "c172p-approach.toml")
    setup = Setup.of(s, load_profile("c172p"))
    blocks = []

    def observer(block: np.ndarray) -> None:
        blocks.append(block)
        if len(blocks) == 2:
            raise FlightModelError("JSBSim failed: injected")

    with pytest.raises(FlightModelError) as err:
        fly_jsbsim(setup, setup.make_law(), observer=observer)
    assert str(err.value) == f"{s.source}: flying c172p: JSBSim failed: injected"
    assert sum(len(b) for b in blocks) == 40  # two seconds at 20 Hz reached the observer


def test_the_rung_flies_the_law_and_the_set_up_it_is_given():
    """The law handed in, not the set-up's own (pure pursuit where the scenario says dnf),
    and the set-up handed in, not one rebuilt from the scenario (a 3 s flight where the
    scenario's [flight] gives 300 s)."""
    s = nav.load_scenario(SCENARIOS / "c172p-approach.toml")
    setup = dataclasses.replace(Setup.of(s, load_profile("c172p")), duration=3.0)
    r = fly_jsbsim(setup, make_law("pure-pursuit", s, setup.vehicle))
    assert r.law_name == "pure-pursuit" and s.law == "dnf"
    assert r.status == "timeout" and r.t[-1] == pytest.approx(3.0)
