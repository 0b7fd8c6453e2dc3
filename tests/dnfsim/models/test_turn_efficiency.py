"""The reduced rung's turn efficiency (dnfsim.models.reduced): the lift tilted by ``mu``,
``tan(mu) = eta tan(phi)``, against its closed form (the steady level turn's rate and
load factor), and against real JSBSim: the f16, whose TECS does not coordinate its turns,
turns slower than ``g tan(phi) / V`` and pulls less than ``1 / cos(phi)``, both as the one
identified ``eta`` says; the c172p turns as the coordinated turn does."""

import math

import numpy as np
import pytest

from dnfsim.models.reduced import ReducedParams, ReducedVehicle, step_response
from fdm_bridge import load_profile
from fdm_bridge.aircraft import Aircraft
from fdm_bridge.frames import GeoReference
from fdm_bridge.guidance import G0_MPS2
from fdm_bridge.trim import InitialCondition
from tests.dnfsim.models.test_energy import PARAMS, H, _limits


def _steady_turn(eta: float, bank: float, v0: float = 50.0, seconds: float = 30.0):
    """The rung held at ``bank``, level, at ``v0`` for ``seconds``: its last second's
    heading rate, its load factor and flight path at the end."""
    params = ReducedParams(**(vars(PARAMS) | {"turn_efficiency": eta}))
    v = ReducedVehicle(params, _limits(), [0.0, 0.0, 0.0], 0.0, 0.0, v0, bank)
    for _ in range(round(seconds / 0.05) - 20):
        step_response(v, 0.0, bank, v0, 0.05, H)
    heading = v.heading
    for _ in range(20):
        step_response(v, 0.0, bank, v0, 0.05, H)
    return v.heading - heading, v.load_factor, v.gamma_air


@pytest.mark.parametrize("eta", [1.0, 0.8, 0.6])
@pytest.mark.parametrize("bank_deg", [20.0, 45.0])
def test_the_lift_is_tilted_by_mu(eta, bank_deg):
    """A steady level turn at bank phi: tan(mu) = eta tan(phi), the heading turns at
    g tan(mu) / V (eta times the coordinated turn's rate) on the load n = 1 / cos(mu), and
    the flight path is held."""
    v0, bank = 50.0, math.radians(bank_deg)
    rate, load, gamma = _steady_turn(eta, bank, v0)
    mu = math.atan(eta * math.tan(bank))
    assert rate == pytest.approx(G0_MPS2 * math.tan(mu) / v0, rel=2e-3)
    assert rate == pytest.approx(eta * G0_MPS2 * math.tan(bank) / v0, rel=2e-3)
    assert load == pytest.approx(1.0 / math.cos(mu), rel=1e-3)
    assert gamma == pytest.approx(0.0, abs=1e-4)


def _jsbsim_turn(name: str, bank_deg: float) -> tuple[float, float, float]:
    """JSBSim's steady turn at the profile's trim point: 25 s at ``bank_deg``, then over the
    next 10 s the course rate over ``g tan(phi) / V``, the mean n_z and the airspeed."""
    profile = load_profile(name)
    with Aircraft(profile) as aircraft:
        steps = round(1.0 / (20.0 * aircraft.dt_s))
        s0 = aircraft.start(InitialCondition(ref=GeoReference(h_m=profile.trim.altitude_m)))
        rows = []
        for _ in range(35 * 20):
            s = aircraft.state()
            rows.append((s.t_s, s.euler_rad[0], s.course_rad, s.airspeed_mps, s.load_factor))
            aircraft.set_references(s0.course_rad, 0.0, math.radians(bank_deg),
                                    s0.airspeed_mps, False)  # fmt: skip
            aircraft.run(steps)
    a = np.array(rows)[25 * 20 :]
    t, bank, course, airspeed, load = a.T
    rate = np.polyfit(t, np.unwrap(course), 1)[0]
    coordinated = G0_MPS2 * math.tan(float(np.mean(bank))) / float(np.mean(airspeed))
    return rate / coordinated, float(np.mean(load)), float(np.mean(bank))


@pytest.mark.jsbsim
def test_the_f16_slips_in_its_turns_as_one_eta_says():
    """The f16 in a steady 45 deg turn turns at 0.75-0.85 of the coordinated rate (measured
    0.79 at 15, 30 and 45 deg) and pulls n_z 1/cos(mu) of that same eta (1.25 against the
    coordinated 1.41), within 0.04 g; the c172p turns at 0.97-1.0 of it. Each profile's
    ``[envelope] turn_efficiency``, which the guidance adapter banks by, is this measured
    eta within 0.02."""
    eta, load, bank = _jsbsim_turn("f16", 45.0)
    assert 0.75 < eta < 0.85
    assert eta == pytest.approx(load_profile("f16").envelope.turn_efficiency, abs=0.02)
    mu = math.atan(eta * math.tan(bank))
    assert load == pytest.approx(1.0 / math.cos(mu), abs=0.04)
    assert load < 1.0 / math.cos(bank) - 0.1
    eta, _, _ = _jsbsim_turn("c172p", 45.0)
    assert 0.97 < eta < 1.01
    assert eta == pytest.approx(load_profile("c172p").envelope.turn_efficiency, abs=0.02)
