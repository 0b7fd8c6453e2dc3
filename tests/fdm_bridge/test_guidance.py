"""The guidance adapter: every translation in closed form, at the speeds and angles where
each limit binds differently (floor speed, rate cap at low and high airspeed, gamma clip,
bank at gamma != 0, wind), the turn-direction latch and the course-rate feed-forward."""

import math

import pytest

import nav
from fdm_bridge import load_profile
from fdm_bridge.guidance import G0_MPS2, AirState, Guidance, GuidanceSettings
from fdm_bridge.setup import limits_of
from tests.conftest import shared

MPU, DT = 36.0, 0.05


@pytest.fixture(scope=shared)
def c172p():
    return load_profile("c172p")


def _cmd(**kw):
    base = dict(u=1.0, omega1=0.0, omega2=0.0, omega3=0.0, phi1_d=0.0, phi2_d=0.0, phi3_d=0.0,
                v=0.5, v_x=-1.0, v_y=0.0, v_z=0.0, x_along=-10.0, u_raw=1.0,
                backwards=0.0)  # fmt: skip
    base.update(kw)
    return nav.Command(**base)


def _air(course=0.0, heading=None, gamma=0.0, bank=0.0, tas=55.0, ratio=1.0, ground=None,
         alt=1500.0):  # fmt: skip
    return AirState(course, course if heading is None else heading, gamma, bank, tas, ratio,
                    tas * math.cos(gamma) if ground is None else ground, alt)  # fmt: skip


def _guidance(profile, ref=None, **settings):
    s = GuidanceSettings(limits_of(profile), MPU, 1.0, DT, **settings)
    return Guidance(s, airspeed_ref_mps=ref)


def test_speed_translation(c172p):
    env = c172p.envelope
    v_floor = 1.2 * env.min_airspeed_mps / math.sqrt(math.cos(env.max_bank_rad))
    assert v_floor == pytest.approx(38.53, abs=0.01)  # not the stall speed (27 m/s)
    # inside [v_floor, cruise]: u * mpu passes
    r = _guidance(c172p, ref=45.0)(_cmd(u=45.0 / MPU), _air())
    assert r.airspeed_mps == pytest.approx(45.0) and not r.speed_clipped
    # above cruise: clipped at cruise
    r = _guidance(c172p, ref=env.cruise_airspeed_mps)(_cmd(u=20.0), _air())
    assert r.airspeed_mps == env.cruise_airspeed_mps and r.speed_clipped
    # below the floor: clipped at the floor speed, not at the stall speed
    r = _guidance(c172p, ref=v_floor)(_cmd(u=30.0 / MPU), _air())
    assert r.airspeed_mps == pytest.approx(v_floor) and r.speed_clipped
    # slewed at the profile's rate from the previous reference
    g = _guidance(c172p, ref=40.0)
    step = c172p.actuators.airspeed_ref_rate_mps2 * DT
    assert g(_cmd(u=20.0), _air()).airspeed_mps == pytest.approx(40.0 + step)
    assert g(_cmd(u=20.0), _air()).airspeed_mps == pytest.approx(40.0 + 2 * step)
    # calibrated: where TAS = 1.2 CAS the true-airspeed limit is 1.2 times higher
    cruise = 1.2 * env.cruise_airspeed_mps
    r = _guidance(c172p, ref=cruise)(_cmd(u=20.0), _air(tas=60.0, ratio=1.2))
    assert r.airspeed_mps == pytest.approx(cruise)
    # u * mpu is a true airspeed: 50 m/s TAS is 41.7 m/s CAS, inside [floor, cruise]
    r = _guidance(c172p, ref=50.0)(_cmd(u=50.0 / MPU), _air(tas=50.0, ratio=1.2))
    assert r.airspeed_mps == pytest.approx(50.0) and not r.speed_clipped
    # reversing: forward at the floor speed, flagged as reversing, not as a speed clip
    r = _guidance(c172p, ref=v_floor)(_cmd(u=-3.0), _air())
    assert r.reversing and not r.speed_clipped and r.airspeed_mps == pytest.approx(v_floor)


@pytest.mark.parametrize(
    "tas, binding", [(30.0, "max_turn_rate"), (70.0, "bank")], ids=["slow", "fast"]
)
def test_rate_cap_binds_on_the_turn_rate_when_slow_and_on_the_bank_when_fast(c172p, tas,
                                                                             binding):  # fmt: skip
    env = c172p.envelope
    bank_cap = G0_MPS2 * math.tan(env.max_bank_rad) / tas
    assert (bank_cap > env.max_turn_rate_rps) == (binding == "max_turn_rate")
    r = _guidance(c172p)(_cmd(phi3_d=2.0), _air(tas=tas))
    assert r.rate_capped
    assert r.turn_rate_rps == pytest.approx(min(bank_cap, env.max_turn_rate_rps))
    expected_bank = math.atan(tas * r.turn_rate_rps / G0_MPS2)
    assert r.bank_rad == pytest.approx(expected_bank)
    if binding == "bank":
        assert r.bank_rad == pytest.approx(env.max_bank_rad)
    else:
        assert r.bank_rad < env.max_bank_rad


@pytest.mark.parametrize("gamma_deg", [0.0, 20.0, -12.0])
def test_coordinated_bank_is_v_chi_dot_over_g_at_any_gamma(c172p, gamma_deg):
    """A coordinated turn at constant gamma: L sin(phi) = m V cos(gamma) chi_dot and
    L cos(phi) = m g cos(gamma), so tan(phi) = V chi_dot / g whatever gamma is."""
    gamma = math.radians(gamma_deg)
    error = math.radians(5.0)  # inside the proportional region: rate = K error
    r = _guidance(c172p)(_cmd(phi3_d=error), _air(gamma=gamma))
    assert not r.rate_capped
    assert r.bank_rad == pytest.approx(math.atan(55.0 * r.turn_rate_rps / G0_MPS2), rel=1e-12)


def test_bank_in_wind_is_the_air_relative_turn(c172p):
    """Crabbing 10 deg with 60 m/s over ground at 55 m/s airspeed: psi_dot = V_g chi_dot /
    (V_a cos(chi - psi)), tan(phi) = V_a psi_dot / g."""
    crab = math.radians(10.0)
    air = _air(course=0.0, heading=-crab, tas=55.0, ground=60.0)
    r = _guidance(c172p)(_cmd(phi3_d=math.radians(5.0)), air)
    psi_dot = 60.0 * r.turn_rate_rps / (55.0 * math.cos(crab))
    assert r.bank_rad == pytest.approx(math.atan(55.0 * psi_dot / G0_MPS2), rel=1e-12)
    # the cap is the air-relative one: g tan(phi_max) / V_a in heading rate
    r = _guidance(c172p)(_cmd(phi3_d=2.0), air)
    psi_dot = 60.0 * r.turn_rate_rps / (55.0 * math.cos(crab))
    env = c172p.envelope
    cap = min(G0_MPS2 * math.tan(env.max_bank_rad) / 55.0, env.max_turn_rate_rps)
    assert psi_dot == pytest.approx(cap, rel=1e-12)


@pytest.mark.parametrize("eta", [1.0, 0.78, 0.5])
def test_a_slipping_turn_banks_more_for_the_same_rate_and_caps_lower(c172p, eta):
    """An aircraft whose steady turn at bank phi turns at ``eta g tan(phi) / V`` (the
    profile's ``turn_efficiency``): the adapter asks the bank of that turn, ``tan(phi) = V
    chi_dot / (eta g)``, and its cap is ``eta g tan(phi_max) / V``; the law is told the same
    turn radius (``vehicle_limits``)."""
    from fdm_bridge.setup import vehicle_limits

    slipping = c172p.with_overrides({"envelope.turn_efficiency": eta})
    assert slipping.envelope.turn_efficiency == eta
    r = _guidance(slipping)(_cmd(phi3_d=math.radians(5.0)), _air(tas=70.0))
    assert not r.rate_capped
    assert math.tan(r.bank_rad) == pytest.approx(70.0 * r.turn_rate_rps / (eta * G0_MPS2),
                                                 rel=1e-12)  # fmt: skip
    r = _guidance(slipping)(_cmd(phi3_d=2.0), _air(tas=70.0))
    cap = eta * G0_MPS2 * math.tan(c172p.envelope.max_bank_rad) / 70.0
    assert r.rate_capped and r.turn_rate_rps == pytest.approx(cap, rel=1e-12)
    assert r.bank_rad == pytest.approx(c172p.envelope.max_bank_rad, rel=1e-12)
    cruise = c172p.envelope.cruise_airspeed_mps
    rate = min(eta * G0_MPS2 * math.tan(c172p.envelope.max_bank_rad) / cruise,
               c172p.envelope.max_turn_rate_rps)  # fmt: skip
    assert vehicle_limits(slipping, MPU).max_turn_rate == pytest.approx(rate, rel=1e-12)


def test_proportional_region_and_feed_forward(c172p):
    region = math.radians(30.0)
    cap = min(G0_MPS2 * math.tan(c172p.envelope.max_bank_rad) / 55.0,
              c172p.envelope.max_turn_rate_rps)  # fmt: skip
    r = _guidance(c172p)(_cmd(phi3_d=region / 2), _air())
    assert r.turn_rate_rps == pytest.approx(cap / 2) and not r.rate_capped
    r = _guidance(c172p)(_cmd(phi3_d=region * 1.5), _air())
    assert r.turn_rate_rps == pytest.approx(cap) and r.rate_capped
    # the demanded course moving at 0.1 rad/s, the aircraft on it: the feed-forward alone
    g = _guidance(c172p)
    g(_cmd(phi3_d=0.0), _air(course=0.0))
    r = g(_cmd(phi3_d=0.1 * DT), _air(course=0.1 * DT))
    assert r.turn_rate_rps == pytest.approx(0.1)
    # a jump of the demand (the front-side switch) is not a rate
    r = g(_cmd(phi3_d=0.1 * DT + 2.0, backwards=0.0), _air(course=0.1 * DT + 2.0))
    assert r.turn_rate_rps == pytest.approx(0.0, abs=1e-12)


def test_turn_direction_is_latched_across_180_degrees(c172p):
    """Turning left towards a demand 170 deg away: when the error crosses 180 deg the
    latched adapter keeps turning left; the plain one flips to the right."""
    latched, plain = _guidance(c172p), _guidance(c172p, lateral="plain")
    left = math.radians(-170.0)
    for g in (latched, plain):
        assert g(_cmd(phi3_d=left), _air()).turn_rate_rps < 0
    right = math.radians(175.0)  # the same demand seen after the course moved on
    assert latched(_cmd(phi3_d=right), _air()).turn_rate_rps < 0
    assert plain(_cmd(phi3_d=right), _air()).turn_rate_rps > 0
    # the latch lets go once the error is back inside 180 deg - band
    assert latched(_cmd(phi3_d=math.radians(90.0)), _air()).turn_rate_rps > 0


def test_gamma_clip_and_front_side(c172p):
    env = c172p.envelope
    r = _guidance(c172p)(_cmd(phi2_d=math.radians(30)), _air())
    assert r.gamma_clipped and r.gamma_rad == pytest.approx(env.max_climb_gamma_rad)
    r = _guidance(c172p)(_cmd(phi2_d=math.radians(-30)), _air())
    assert r.gamma_clipped and r.gamma_rad == pytest.approx(-env.max_descent_gamma_rad)
    r = _guidance(c172p)(_cmd(phi2_d=math.radians(2)), _air())
    assert not r.gamma_clipped and r.gamma_rad == pytest.approx(math.radians(2))
    # a climb table: the limits at the current calibrated airspeed, bank and altitude
    seen = []

    def table(cas, bank, alt):
        seen.append((cas, bank, alt))
        return math.radians(3.0), math.radians(1.0)

    g = _guidance(c172p, climb_limits=table)
    r = g(_cmd(phi2_d=math.radians(5)), _air(tas=60.0, ratio=1.2, bank=0.3, alt=2500.0))
    assert r.gamma_rad == pytest.approx(math.radians(1.0)) and r.gamma_clipped
    assert seen == [(pytest.approx(50.0), 0.3, 2500.0)]
    # front side: the nose against the motion -> fly the motion (course + pi, -gamma)
    r = _guidance(c172p)(_cmd(backwards=1.0, phi3_d=0.0, phi2_d=0.05), _air(course=math.pi))
    assert r.front_side and abs(r.course_rad) == pytest.approx(math.pi)
    assert r.gamma_rad == pytest.approx(-0.05)
    # paper bank mode flies phi1_d, clipped
    r = _guidance(c172p, bank_mode="paper")(_cmd(phi1_d=2.0), _air())
    assert r.bank_rad == pytest.approx(env.max_bank_rad)


def test_climb_table_is_looked_up_every_0_2_s_and_held_between(c172p):
    """At a 20 Hz guidance rate the table is read at the 1st, 5th, 9th call (5 Hz, as the
    TECS loop reads it); the limits read are held in between."""
    calls = []

    def table(cas, bank, alt):
        calls.append(alt)
        return math.radians(3.0), math.radians(1.0 + len(calls))

    g = _guidance(c172p, climb_limits=table)
    flown = [g(_cmd(phi2_d=0.5), _air(alt=1000.0 + i)).gamma_rad for i in range(9)]
    assert calls == [1000.0, 1004.0, 1008.0]
    assert flown == pytest.approx([math.radians(2.0)] * 4 + [math.radians(3.0)] * 4
                                  + [math.radians(4.0)])  # fmt: skip


def test_climb_table_at_a_slow_guidance_rate_is_read_at_every_call(c172p):
    """At 4 Hz (0.25 s, longer than the 0.2 s period) every call reads the table."""
    calls = []

    def table(cas, bank, alt):
        calls.append(alt)
        return math.radians(3.0), math.radians(1.0)

    g = Guidance(GuidanceSettings(limits_of(c172p), MPU, 1.0, 0.25, climb_limits=table))
    for i in range(3):
        g(_cmd(phi2_d=0.5), _air(alt=1000.0 + i))
    assert calls == [1000.0, 1001.0, 1002.0]
