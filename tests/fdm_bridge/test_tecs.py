"""Both inner loops on real JSBSim: step responses of bank, flight-path angle and airspeed
on every profile at the guidance's floor speed and at cruise, the energy responses of
TECS (a pure speed step holds the altitude, a pure climb step holds the speed), bank
reversals, the climbing turn, alpha and load-factor protection, the start, the fingerprint.

Metrics (:mod:`fdm_bridge.autopilot.checks`): rise 10 -> 90 %, overshoot in percent of the
step, steady error = |mean of the last 3 s - the step's end|. Bounds are the values measured
on the bundled profiles with margin; the measured values are in docs/autopilot.md.
"""

import dataclasses
import functools
import math

import numpy as np
import pytest

from fdm_bridge import Aircraft, GeoReference, InitialCondition, ProfileError, load_profile
from fdm_bridge.aircraft import KT_TO_MPS
from fdm_bridge.autopilot import AUTOPILOTS, checks
from fdm_bridge.build import inner_loop_fingerprint
from fdm_bridge.climb_table import remove_section
from fdm_bridge.profile import profile_from_text
from fdm_bridge.properties import CONTROL, INTEGRATOR_START, TECS, TECS_OPTIONAL, TRIM

pytestmark = pytest.mark.jsbsim  # flies JSBSim (`make test-fast` leaves it out)

PROFILES = ("J3Cub", "c172p", "f16", "t6texan2")
SPEEDS = ("floor", "cruise")
DEG = math.radians
PA_PER_PSF = 47.880259  # JSBSim's dynamic pressure is in psf


@functools.cache
def _profile(name: str):
    return load_profile(name)


def _cas(name: str, speed: str) -> float:
    p = _profile(name)
    return checks.floor_airspeed_mps(p) if speed == "floor" else p.envelope.cruise_airspeed_mps


@functools.cache
def _step(name: str, autopilot: str, kind: str, speed: str) -> checks.Response:
    return checks.step_response(_profile(name), autopilot, kind, _cas(name, speed))


# (autopilot, kind) -> (max rise s, max overshoot %, max steady error in rad or m/s), the
# same for every profile and both speeds (tighter per-profile figures: docs/autopilot.md)
BOUNDS = {
    ("tecs", "bank"): (1.8, 22.0, DEG(0.1)),
    ("tecs", "gamma"): (3.5, 25.0, DEG(0.1)),
    ("tecs", "airspeed"): (12.0, 5.0, 0.1),  # the J3Cub accelerates at 0.06 g at most
    ("classic", "bank"): (2.5, 20.0, DEG(2.5)),  # no integral on the f16: 2.2 deg
    ("classic", "gamma"): (3.5, 25.0, DEG(0.2)),
    ("classic", "airspeed"): (12.0, 25.0, 0.5),
}


@pytest.mark.parametrize("speed", SPEEDS)
@pytest.mark.parametrize("kind", ["bank", "gamma", "airspeed"])
@pytest.mark.parametrize("autopilot", AUTOPILOTS)
@pytest.mark.parametrize("name", PROFILES)
def test_step_response(name, autopilot, kind, speed):
    r = _step(name, autopilot, kind, speed)
    max_rise, max_overshoot, max_steady = BOUNDS[autopilot, kind]
    print(f"{name} {autopilot} {kind} {speed}: rise {r.rise_s:.2f} s, overshoot "
          f"{r.overshoot_pct:.1f} %, steady {r.steady_error:.4g}")  # fmt: skip
    assert r.rise_s <= max_rise
    assert r.overshoot_pct <= max_overshoot
    assert r.steady_error <= max_steady
    env = _profile(name).envelope
    assert np.abs(r.bank_rad).max() <= env.max_bank_rad * 1.15
    assert r.alpha_rad.max() < env.max_alpha_rad
    assert env.min_load_factor < r.load_factor.min() and r.load_factor.max() < env.max_load_factor


# TECS energy responses: what the other quantity may move while one is stepped
HOLD_ALTITUDE_M = {"J3Cub": 7.0, "c172p": 8.0, "t6texan2": 6.0, "f16": 10.0}  # +10 kt
HOLD_AIRSPEED_MPS = {"J3Cub": 0.5, "c172p": 0.5, "t6texan2": 0.5, "f16": 0.6}  # +3 deg


HOLDS = {  # the step -> what it must hold: the Response attribute and its bound
    "airspeed": ("altitude_change_m", HOLD_ALTITUDE_M),
    "gamma": ("airspeed_change_mps", HOLD_AIRSPEED_MPS),
}


@pytest.mark.parametrize("step", HOLDS)
@pytest.mark.parametrize("speed", SPEEDS)
@pytest.mark.parametrize("name", PROFILES)
def test_tecs_step_holds_the_other_quantity(name, speed, step):
    """A speed step holds the altitude, a climb step the airspeed."""
    attribute, bound = HOLDS[step]
    moved = getattr(_step(name, "tecs", step, speed), attribute)
    print(f"{name} {speed} {step} step: {attribute} {moved:.2f}")
    assert moved <= bound[name]


# bank +35 -> -35 deg: the sideslip peak after the reversal
MAX_BETA_REVERSAL = {"J3Cub": DEG(2.5), "c172p": DEG(2.5), "t6texan2": DEG(3.0), "f16": DEG(3.0)}


@pytest.mark.parametrize("speed", SPEEDS)
@pytest.mark.parametrize("name", PROFILES)
def test_bank_reversal_sideslip_is_bounded(name, speed):
    tecs = _step(name, "tecs", "reversal", speed)
    classic = _step(name, "classic", "reversal", speed)
    print(f"{name} {speed}: max beta {math.degrees(tecs.max_beta_rad):.2f} deg "
          f"(classic {math.degrees(classic.max_beta_rad):.2f})")  # fmt: skip
    assert tecs.max_beta_rad <= MAX_BETA_REVERSAL[name]
    assert tecs.max_beta_rad <= classic.max_beta_rad + DEG(0.2)
    assert abs(tecs.value[-1] - tecs.step[1]) < DEG(3.0)  # the reversal completed


# -- the climbing turn -----------------------------------------------------------------
CLIMBING_TURN_S = 240.0


def _saturating_climb(profile) -> float:
    """A flight-path angle 3 deg beyond what the aircraft sustains at cruise in its
    steepest turn (the climb table's), or twice the envelope's climb without a table."""
    env = profile.envelope
    cas = env.cruise_airspeed_mps
    if profile.climb_table is None:
        return 2.0 * env.max_climb_gamma_rad
    climb = profile.climb_table.max_climb_rad_at(cas, env.max_bank_rad, profile.trim.altitude_m)
    return max(climb, 0.0) + DEG(3.0)


def _check_no_stall(r: checks.Response, profile) -> None:
    env, ap = profile.envelope, profile.autopilot_settings
    assert r.stalled_at_s is None
    assert r.alpha_rad.max() < env.max_alpha_rad - ap.alpha_margin_rad + DEG(1.0)
    # speed priority: never slower than the reference (the start's true airspeed) less the
    # deficit of full priority
    assert r.airspeed_mps.min() >= r.airspeed_mps[0] - ap.underspeed_full_mps - 0.5
    assert env.min_load_factor < r.load_factor.min() and r.load_factor.max() < env.max_load_factor


@pytest.mark.parametrize("name", PROFILES)
def test_climbing_turn_does_not_stall(name):
    """More climb than the aircraft has, in its steepest turn at cruise: TECS clips the
    flight-path angle to the climb table and holds the speed."""
    profile = _profile(name)
    env = profile.envelope
    r = checks.climbing_turn(profile, "tecs", _saturating_climb(profile), env.max_bank_rad,
                             env.cruise_airspeed_mps, CLIMBING_TURN_S)  # fmt: skip
    print(f"{name}: min TAS {r.airspeed_mps.min():.1f} m/s, max alpha "
          f"{math.degrees(r.alpha_rad.max()):.1f} deg, full throttle "
          f"{r.full_throttle_s:.0f} s")  # fmt: skip
    _check_no_stall(r, profile)
    assert r.altitude_m[-1] > r.altitude_m[0]  # it climbs all the same


@pytest.mark.parametrize("name", PROFILES)
def test_climbing_turn_without_climb_table_speed_priority(name):
    """No table to clip to (the envelope's climb widened to 20 deg): the throttle sits at
    its stop and speed priority alone keeps the aircraft out of the stall."""
    base = _profile(name)
    bare = profile_from_text(remove_section(base.text), base.source)
    profile = bare.with_overrides({"envelope.max_climb_gamma_deg": 20.0})
    env = profile.envelope
    r = checks.climbing_turn(profile, "tecs", DEG(15.0), env.max_bank_rad,
                             env.cruise_airspeed_mps, CLIMBING_TURN_S)  # fmt: skip
    print(f"{name}: min TAS {r.airspeed_mps.min():.1f} m/s, max alpha "
          f"{math.degrees(r.alpha_rad.max()):.1f} deg, full throttle "
          f"{r.full_throttle_s:.0f} s")  # fmt: skip
    # three quarters of the time at the stop (the f16 slews into its climb at 1 g: 191 s)
    assert r.full_throttle_s > 0.75 * CLIMBING_TURN_S
    _check_no_stall(r, profile)


def test_classic_climbing_turn_stalls_the_c172p():
    """The finding TECS fixes: gamma 5 deg in a 45 deg bank at cruise, the classic loop
    saturates the throttle and trades the speed for the climb until the stall."""
    profile = _profile("c172p")
    env = profile.envelope
    r = checks.climbing_turn(profile, "classic", DEG(5.0), env.max_bank_rad,
                             env.cruise_airspeed_mps, 400.0)  # fmt: skip
    assert r.stalled_at_s is not None
    assert r.full_throttle_s > 0.9 * r.stalled_at_s


# -- envelope protection ---------------------------------------------------------------
# -- turbulence ---------------------------------------------------------------------------
MODERATE = 4  # JSBSim's Milspec severity


@pytest.mark.parametrize("name", PROFILES)
def test_tecs_in_moderate_turbulence_adds_little_to_what_the_air_does(name):
    """A minute of level flight in moderate turbulence (two seeds): the TECS loop stays
    inside the envelope and spreads the load factor at most twice as far as the classic loop
    (an energy loop flies the airspeed's gusts too: 1.2 .. 1.8 times measured; its airspeed
    rate, once differentiated from the gusty airspeed, pitched the c172p through -0.5 ..
    3.4 g, and a Dutch roll of the J3Cub's sideslip loop stalled it)."""
    profile = _profile(name)
    env = profile.envelope
    cas = profile.trim.calibrated_airspeed_kts * KT_TO_MPS
    for seed in (102, 103):
        tecs = checks.turbulent_hold(profile, "tecs", MODERATE, seed, cas)
        classic = checks.turbulent_hold(profile, "classic", MODERATE, seed, cas)
        spread = [float(np.abs(r.load_factor - 1.0).max()) for r in (tecs, classic)]
        print(f"{name} seed {seed}: max |n_z - 1| tecs {spread[0]:.2f}, classic {spread[1]:.2f}")
        assert tecs.stalled_at_s is None
        assert (
            env.min_load_factor
            < tecs.load_factor.min()
            <= tecs.load_factor.max()
            < env.max_load_factor
        )
        assert spread[0] <= 2.0 * spread[1]


def _fly(profile, autopilot, refs_of, seconds):
    """Fly ``refs_of(s0)`` references from the trim point; (max alpha, min n_z, max n_z)."""
    with Aircraft(profile, autopilot=autopilot) as aircraft:
        s0 = aircraft.start(InitialCondition(ref=GeoReference(h_m=profile.trim.altitude_m)))
        refs = refs_of(s0)
        worst = [-math.inf, math.inf, -math.inf]
        for _ in range(round(seconds * 20)):
            aircraft.set_references(*refs)
            aircraft.run(6)
            s = aircraft.state()
            worst = [max(worst[0], s.alpha_rad), min(worst[1], s.load_factor),
                     max(worst[2], s.load_factor)]  # fmt: skip
    return worst


@pytest.mark.parametrize("bank_deg", [0.0, 45.0])
@pytest.mark.parametrize("name", PROFILES)
def test_alpha_protection_stops_short_of_the_stall(name, bank_deg):
    """Asked for 70 % of the lowest level speed: alpha stops at the protection, below the
    stall status' limit (steady: max_alpha - margin + balance_limit / alpha_gain)."""
    profile = _profile(name)
    env, ap = profile.envelope, profile.autopilot_settings

    def refs(s0):
        tas = 0.7 * env.min_airspeed_mps * s0.airspeed_mps / s0.calibrated_airspeed_mps
        return s0.course_rad, 0.0, DEG(bank_deg), tas, False

    alpha, _, _ = _fly(profile, "tecs", refs, 90.0)
    steady = env.max_alpha_rad - ap.alpha_margin_rad + ap.balance_limit_rad / ap.alpha_gain
    print(f"{name} bank {bank_deg}: max alpha {math.degrees(alpha):.2f} deg")
    assert alpha <= steady + DEG(0.5)
    assert alpha < env.max_alpha_rad


@pytest.mark.parametrize("gamma_deg", [25.0, -25.0])
@pytest.mark.parametrize("name", ["t6texan2", "f16"])
def test_load_factor_protection_on_a_hard_pull_and_push(name, gamma_deg):
    """A 25 deg climb, and a 25 deg dive, asked at cruise with the flight-path slew limits
    lifted (60 deg/s, 20 g): the pull and the push stay inside the load-factor limits (the push
    protection once had its sign inverted: it pushed the f16 on to -3.6 g, "upset")."""
    profile = _profile(name).with_overrides(
        {
            "actuators.gamma_ref_rate_deg_s": 60.0,
            "autopilot.gamma_slew_load_factor": 20.0,
            "envelope.max_climb_gamma_deg": 30.0,
            "envelope.max_descent_gamma_deg": 30.0,
            "envelope.min_load_factor": -1.0,  # the protection acts from -0.5 / 0 g
        }
    )
    env = profile.envelope
    _, n_min, n_max = _fly(profile, "tecs", lambda s0: (s0.course_rad, DEG(gamma_deg), 0.0,
                                                        s0.airspeed_mps, False), 30.0)  # fmt: skip
    print(f"{name} gamma {gamma_deg}: n_z {n_min:.2f} .. {n_max:.2f} g")
    assert env.min_load_factor < n_min and n_max < env.max_load_factor


# -- the gain schedule ---------------------------------------------------------------
# the schedule's gain -> (its [autopilot] setting, the sign the loop applies, the power of
# f = sqrt(qbar_ref / qbar) it scales with on a "surfaces" FCS; docs/autopilot.md)
SCHEDULED = {
    "bank-kp": ("bank_kp", 1.0, 1), "bank-ki": ("bank_ki", 1.0, 1),
    "roll-kd": ("roll_rate_kd", -1.0, 1), "balance-kp": ("balance_kp", 1.0, 1),
    "balance-ki": ("balance_ki", 1.0, 1), "pitch-kd": ("pitch_rate_kd", 1.0, 1),
    "turn-compensation": ("turn_compensation", -1.0, 2),
    "sideslip-kp": ("sideslip_kp", 1.0, 1), "sideslip-ki": ("sideslip_ki", 1.0, 1),
    "yaw-kd": ("yaw_rate_kd", 1.0, 1),
}  # fmt: skip
# every gain non-zero (a zero gain is never scheduled): the f16's damping and sideslip loops
# switched on as a user's fbw profile would, the c172p's roll and yaw dampers
DAMPED = {"autopilot.roll_rate_kd": 0.1, "autopilot.yaw_rate_kd": 0.1}
USER_FBW = DAMPED | {"autopilot.pitch_rate_kd": 0.2, "autopilot.sideslip_kp": 1.0,
                     "autopilot.sideslip_ki": 0.2}  # fmt: skip


@pytest.mark.parametrize(("name", "overrides"), [("c172p", DAMPED), ("f16", USER_FBW)])
def test_gains_scale_with_dynamic_pressure_on_surfaces_and_not_on_a_fbw_stick(name, overrides):
    """At the floor speed, a second after the trim: on the c172p's surfaces every loop gain
    JSBSim applies is the profile's times ``f = sqrt(qbar_ref / qbar)`` (the turn
    compensation ``f**2``), ``f`` from the dynamic pressure of the reference airspeed; the
    f16's fbw stick (pitch damping and the sideslip loop on) has no scheduled gain: its
    loops apply the profile's numbers at any airspeed, although ``f`` is far from 1."""
    profile = _profile(name).with_overrides(overrides)
    ap = profile.autopilot_settings
    aircraft, _ = checks._start(profile, "tecs", checks.floor_airspeed_mps(profile))
    with aircraft:
        aircraft.run(120)
        fdm = aircraft._fdm
        has = fdm.get_property_manager().hasNode
        f = fdm["dnf/sched/speed-factor"]
        qbar_pa = fdm["aero/qbar-psf"] * PA_PER_PSF
        applied = {g: fdm[f"dnf/sched/{g}"] for g in SCHEDULED if has(f"dnf/sched/{g}")}
    qbar_ref_pa = 0.5 * 1.225 * ap.reference_airspeed_mps**2
    print(f"{name}: f {f:.3f}, scheduled {sorted(applied)}")
    assert f == pytest.approx(math.sqrt(qbar_ref_pa / qbar_pa), rel=0.01)
    assert f > 1.2  # below the reference airspeed: a schedule would show
    if profile.fcs_kind == "fbw":
        assert applied == {}
        return
    assert set(applied) == set(SCHEDULED)
    for gain, (setting, sign, power) in SCHEDULED.items():
        expected = sign * getattr(ap, setting) * f**power
        assert applied[gain] == pytest.approx(expected, rel=1e-9), gain


# -- start, choice, fingerprint ------------------------------------------------------
@pytest.mark.parametrize("name", PROFILES)
def test_tecs_start_hands_over_the_trimmed_commands(name):
    """A banked, climbing start: every command equals JSBSim's trimmed one, although the
    turn compensation and the climb table's throttle feed-forward are not zero there."""
    profile = _profile(name)
    with Aircraft(profile, autopilot="tecs") as aircraft:
        initial = InitialCondition(ref=GeoReference(h_m=profile.trim.altitude_m),
                                   gamma_rad=DEG(1.0), bank_rad=DEG(20.0))  # fmt: skip
        s0 = aircraft.start(initial)
        fdm = aircraft._fdm
        has = fdm.get_property_manager().hasNode
        for demand, pid, command in (
            (TECS.elevator_demand, TRIM.elevator, CONTROL.elevator_cmd_norm),
            (TECS_OPTIONAL.throttle_demand, TRIM.throttle, CONTROL.throttle_cmd_norm),
            (TECS_OPTIONAL.rudder_demand, TRIM.rudder, CONTROL.rudder_cmd_norm),
        ):
            actuator_input = demand if has(demand) else pid.removesuffix(INTEGRATOR_START)
            assert fdm[actuator_input] == pytest.approx(fdm[command], abs=1e-4)
        aircraft.set_references(
            s0.course_rad, s0.gamma_rad, s0.euler_rad[0], s0.airspeed_mps, False
        )
        aircraft.run(120)
        s1 = aircraft.state()
    assert abs(s1.gamma_rad - s0.gamma_rad) < DEG(0.2)
    assert abs(s1.euler_rad[0] - s0.euler_rad[0]) < DEG(0.5)


def test_autopilot_choice_is_recorded_and_checked():
    profile = _profile("c172p")
    assert profile.autopilot is not None and profile.autopilot.kind == "tecs"
    with Aircraft(profile) as default, Aircraft(profile, autopilot="classic") as classic:
        assert default.autopilot == "tecs" and classic.autopilot == "classic"
    with pytest.raises(ProfileError, match=r"c172p\.toml: autopilot: must be one of tecs, classic"):
        Aircraft(profile, autopilot="pid")
    bare = dataclasses.replace(profile, autopilot=None)
    assert bare.autopilot_settings.kind == "classic"  # a profile without [autopilot]


def test_fingerprint_follows_the_inner_loop():
    c172p = _profile("c172p")
    first = inner_loop_fingerprint(c172p, "tecs")
    assert first == inner_loop_fingerprint(load_profile("c172p"), "tecs")  # stable
    assert len(first) == 64 and first != inner_loop_fingerprint(c172p, "classic")
    assert first != inner_loop_fingerprint(
        c172p.with_overrides({"autopilot.energy_kp": 1.0}), "tecs"
    )
    bare = profile_from_text(remove_section(c172p.text), c172p.source)
    assert first != inner_loop_fingerprint(bare, "tecs")  # the climb table is in the loop
    # the classic loop does not read [autopilot]
    tuned = c172p.with_overrides({"autopilot.energy_kp": 1.0})
    assert inner_loop_fingerprint(tuned, "classic") == inner_loop_fingerprint(c172p, "classic")
