"""The reduced rung's turn (dnfsim.models.reduced): the lift tilted by ``mu``,
``tan(mu) = eta tan(phi)``, against its closed form (the steady level turn's rate and
load factor), and against real JSBSim: the f16, whose TECS does not coordinate its turns,
turns slower than ``g tan(phi) / V`` and pulls less than ``1 / cos(phi)``, both as the one
identified ``eta`` says; the c172p turns as the coordinated turn does. The turn entry:
the sideslip's lag and the turn compensation's washed-out excess load, in closed form and
as identified on the f16."""

import dataclasses
import math

import numpy as np
import pytest

from dnfsim.ladder.identify import identify
from dnfsim.models.reduced import ReducedParams, ReducedVehicle, step_response
from fdm_bridge import load_profile
from fdm_bridge.aircraft import Aircraft
from fdm_bridge.frames import GeoReference
from fdm_bridge.guidance import G0_MPS2
from fdm_bridge.trim import InitialCondition
from tests.dnfsim.models.test_energy import PARAMS, H, _limits, _vehicle
from tests.dnfsim.models.test_ladder import _ref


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


def _entry(**changes) -> ReducedParams:
    """A fast, well-damped bank loop and a quick load (the entry's terms stand out)."""
    return dataclasses.replace(PARAMS, roll_rate_max_rps=10.0, bank_omega_rps=3.0,
                               bank_zeta=0.8, bank_lead=0.0, load_tau_s=0.05,
                               **changes)  # fmt: skip


def _turn(params, seconds, bank_deg=45.0, dt=0.05):
    """The reduced rung from wings level into a ``bank_deg`` step, level: per guidance
    sample its heading rate over the coordinated turn's at the bank it has, its load factor
    and its flight path."""
    v = _vehicle(params=params)
    rows = []
    for _ in range(round(seconds / dt)):
        heading = v.heading
        v.advance(_ref(bank=math.radians(bank_deg), airspeed=50.0), dt, (0.0, 0.0, 0.0), 1e3)
        coordinated = G0_MPS2 * math.tan(v.bank) / 50.0
        rows.append(((v.heading - heading) / dt / coordinated, v.load_factor, v.gamma_air))
    return np.array(rows)


def test_the_slip_lag_turns_coordinated_first_and_at_eta_once_it_has_built():
    """``slip_lag_s``: the sideslip builds after the bank, so a slipping aircraft's turn
    starts at the coordinated rate and tends to ``eta`` of it; without the lag it turns at
    ``eta`` of it from the start; the steady turn is the same."""
    p = _entry(turn_efficiency=0.75)
    plain, lagged = _turn(p, 60.0), _turn(dataclasses.replace(p, slip_lag_s=5.0), 60.0)
    assert plain[40, 0] == pytest.approx(0.75, abs=0.01)  # 2 s in
    assert 0.9 < lagged[40, 0] < 0.97  # the slip is building, not built
    short = _turn(dataclasses.replace(p, slip_lag_s=0.5), 2.0)
    assert short[10, 0] > plain[10, 0] + 0.1  # half a second's lag is a lag too
    # a lag shorter than a substep is no lag
    np.testing.assert_allclose(_turn(dataclasses.replace(p, slip_lag_s=1e-3), 10.0),
                               plain[:200], atol=1e-12)  # fmt: skip
    assert lagged[-1, 0] == pytest.approx(0.75, abs=1e-3) and plain[-1, 0] == pytest.approx(
        0.75, abs=1e-3
    )
    assert lagged[-1, 1] == pytest.approx(plain[-1, 1], rel=1e-3)
    coordinated = _turn(dataclasses.replace(p, turn_efficiency=1.0, slip_lag_s=5.0), 60.0)
    np.testing.assert_allclose(coordinated[20:, 0], 1.0, atol=0.02)  # no slip to lag (1 s in)


def test_a_falling_bank_takes_its_sideslip_with_it():
    """Rolled out of a steady slipping turn, the rung flies straight once wings are level:
    the sideslip goes with the bank (a lag both ways would leave ``(1 - eta) s`` of lift
    tilted the other way, a turn back at a quarter of the coordinated rate here); rolled
    into the other side, it builds over ``tau_beta`` again."""
    p = _entry(turn_efficiency=0.75, slip_lag_s=5.0)
    bank = math.radians(45.0)
    mu = math.atan(0.75 * math.tan(bank))
    v = _vehicle(bank=bank, params=p)
    v.load_factor = 1.0 / math.cos(mu)
    for _ in range(60):  # 3 s: rolled out
        v.advance(_ref(bank=0.0, airspeed=50.0), 0.05, (0.0, 0.0, 0.0), 1e3)
    assert abs(v.bank) < math.radians(0.5) and v.slip == pytest.approx(math.tan(v.bank))
    heading = v.heading
    v.advance(_ref(bank=0.0, airspeed=50.0), 0.05, (0.0, 0.0, 0.0), 1e3)
    assert abs(v.heading - heading) / 0.05 < 1e-3 * G0_MPS2 / 50.0
    # reversed into the other side: its sideslip builds there afresh (coordinated first)
    reversal = _vehicle(bank=bank, params=p)
    reversal.load_factor = 1.0 / math.cos(mu)
    for _ in range(40):  # 2 s: through wings level and banked the other way
        reversal.advance(_ref(bank=-bank, airspeed=50.0), 0.05, (0.0, 0.0, 0.0), 1e3)
    heading = reversal.heading
    reversal.advance(_ref(bank=-bank, airspeed=50.0), 0.05, (0.0, 0.0, 0.0), 1e3)
    rate = (reversal.heading - heading) / 0.05
    assert rate / (G0_MPS2 * math.tan(reversal.bank) / 50.0) > 0.9


def test_the_turn_excess_climbs_in_the_entry_and_washes_out():
    """``turn_excess``: the loop's compensation for the bank adds ``c (1 / cos(phi) - 1)``
    of load beyond the turn's at the roll-in (the flight path rises, the turn is tighter)
    and its wash-out ``excess_washout_s`` takes it back: the steady turn is the same; with
    ``c = 0`` the rung is the one without the term, bit for bit."""
    p = _entry()
    plain = _turn(p, 90.0)
    excess = _turn(dataclasses.replace(p, turn_excess=1.0, excess_washout_s=5.0), 90.0)
    assert excess[:100, 2].max() > plain[:100, 2].max() + math.radians(1.0)  # climbs
    assert excess[20, 1] > plain[20, 1] + 0.1  # 1 s in: more load than the turn needs
    assert excess[-1, 1] == pytest.approx(plain[-1, 1], rel=1e-3)
    # once the bank has settled the excess decays as exp(-t / tau_w)
    q = dataclasses.replace(p, turn_excess=1.0, excess_washout_s=5.0)
    v = _vehicle(params=q)
    left = []
    for _ in range(200):
        v.advance(_ref(bank=math.radians(45.0), airspeed=50.0), 0.05, (0.0, 0.0, 0.0), 1e3)
        left.append(math.sqrt(2.0) - 1.0 - v.excess_held)
    assert left[199] / left[99] == pytest.approx(math.exp(-5.0 / 5.0), rel=2e-3)
    assert excess[-1, 2] == pytest.approx(plain[-1, 2], abs=1e-4)
    none = _turn(dataclasses.replace(p, turn_excess=0.0, excess_washout_s=5.0), 90.0)
    np.testing.assert_array_equal(none, plain)
    # washed out within a substep: no excess
    at_once = _turn(dataclasses.replace(p, turn_excess=1.0, excess_washout_s=1e-3), 10.0)
    np.testing.assert_allclose(at_once, plain[:200], atol=1e-12)


def test_a_trimmed_banked_start_has_its_slip_built_and_its_excess_washed_out():
    """A start in a steady turn (the trimmed start) turns at ``eta`` of the coordinated rate
    and holds the slipping turn's load ``1 / cos(mu)`` from its first sample, with the slip
    lag and the turn excess as without them."""
    p = _entry(turn_efficiency=0.75)
    bank = math.radians(40.0)
    mu = math.atan(0.75 * math.tan(bank))
    for q in (p, dataclasses.replace(p, slip_lag_s=5.0, turn_excess=2.0, excess_washout_s=10.0)):
        v = _vehicle(bank=bank, params=q)
        v.load_factor = 1.0 / math.cos(mu)
        v.advance(_ref(bank=bank, airspeed=50.0), 0.05, (0.0, 0.0, 0.0), 1e3)
        assert v.heading / 0.05 == pytest.approx(G0_MPS2 * math.tan(mu) / 50.0, rel=1e-6)
        assert v.load_factor == pytest.approx(1.0 / math.cos(mu), rel=1e-6)
    # beyond 78 deg of bank the compensation is capped where the load is (MIN_COS_BANK):
    # a start there holds it too, as the rung without the excess does
    steep, unbounded = math.radians(80.0), _limits(load_max=10.0, alpha_max=1.0)
    flown = []
    for q in (p, dataclasses.replace(p, turn_excess=2.0, excess_washout_s=10.0)):
        v = _vehicle(bank=steep, limits=unbounded, params=q)
        v.advance(_ref(bank=steep, airspeed=50.0), 0.05, (0.0, 0.0, 0.0), 1e3)
        flown.append((v.load_factor, v.gamma_air, v.heading))
    assert flown[1] == pytest.approx(flown[0], rel=1e-12, abs=1e-15)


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


@pytest.mark.jsbsim
def test_the_f16s_identification_finds_its_turn_entry():
    """The f16 identified: its sideslip builds over seconds (``slip_lag_s`` measured 4.4 s)
    and its TECS turn compensation adds load beyond the slipping turn's (``turn_excess``
    2.9, washed out over 19 s), so that the model follows the turn manoeuvre's flight path
    within 0.5 deg RMS (measured 0.29; 1.35 without them) and its course within 1 deg
    (0.32; 3.2); the c172p, which does not slip, has neither."""
    result, _ = identify(load_profile("f16"))
    p, res = result.params, result.residuals
    assert 2.0 < p.slip_lag_s < 10.0 and 1.5 < p.turn_excess < 4.5
    assert 5.0 < p.excess_washout_s < 40.0
    assert res["turn"]["gamma_deg"] < 0.5 and res["turn"]["course_deg"] < 1.0
    c172p, _ = identify(load_profile("c172p"))
    assert c172p.params.slip_lag_s == 0.0 and c172p.params.turn_excess == 0.0
