"""The JSBSim rung (:mod:`dnfsim.models.jsbsim`): a failure of the flight model inside a
run names the scenario and the aircraft, and the samples taken before it are kept."""

import numpy as np
import pytest

import nav
from dnfsim.models.jsbsim import fly_jsbsim
from fdm_bridge import FlightModelError, load_profile
from fdm_bridge.setup import Setup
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
