"""The metrics a conclusion rests on, against closed forms computed here independently:
cross-track RMS (not the mean) and the height flown below the reference (its sign) in the
comparison, the sample alignment of the tracking figures and of the translation times,
the V metrics' rise tolerance, and the law's bank fade off the axis (0 < fade < 1)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import nav
from dnfsim.compare import deviation, path_comparison
from dnfsim.compare.summary import CURVE_POINTS, cross_track
from fdm_bridge import load_profile
from fdm_bridge.flight_result import FLIGHT_FLAGS
from nav.control import Controller, ControlParams
from nav.navfun import DipolarNavigationFunction
from nav.vmetrics import REL_TOL, v_metrics

pytestmark = pytest.mark.jsbsim  # flies JSBSim (`make test-fast` leaves it out)


def kinematic_path(template: nav.KinematicResult, p: np.ndarray) -> nav.KinematicResult:
    """``template`` with its path replaced by the points ``p`` (N, 3), 1 s apart."""
    state = np.zeros((len(p), 6))
    state[:, :3] = p
    return dataclasses.replace(template, t=np.arange(float(len(p))), state=state)


# --- the comparison: cross-track RMS and the height below the reference ---------------------


@pytest.mark.parametrize("samples", [5, CURVE_POINTS + 5], ids=["points", "curve"])
def test_cross_track_rms_max_and_height_below(paper_result, samples):
    """Flown samples at known distances from a straight reference along x: 3 and 4 units
    below it (down positive) on alternate samples, and one sample 6 units above it. RMS and
    max over samples are closed forms; the RMS is not the mean; the height below is the
    largest downward offset (4), not the largest upward one (6)."""
    ref = np.c_[np.linspace(-10.0, samples + 10.0, 7), np.zeros(7), np.zeros(7)]
    down = np.where(np.arange(samples) % 2 == 0, 3.0, 4.0)
    down[samples // 2] = -6.0  # above the reference
    flown = np.c_[np.arange(float(samples)), np.zeros(samples), down]
    a, b = kinematic_path(paper_result, ref), kinematic_path(paper_result, flown)
    dist, below = deviation(a, b)
    np.testing.assert_allclose(dist, np.abs(down), rtol=1e-12)
    np.testing.assert_allclose(below, down, rtol=1e-12)  # the flown down minus the reference's
    rms = math.sqrt(np.sum(down**2) / samples)
    assert rms > np.mean(np.abs(down)) + 0.01  # the two differ here
    ct = cross_track(a, b, mpu=36.0)
    assert ct["cross_track_rms"] == pytest.approx(rms, rel=1e-12)
    assert ct["cross_track_max"] == pytest.approx(6.0, rel=1e-12)
    assert ct["cross_track_rms_m"] == pytest.approx(36.0 * rms, rel=1e-12)
    pc = path_comparison(a, b, mpu=36.0)
    assert pc["cross_track_rms"] == pytest.approx(rms, rel=1e-12)
    assert pc["cross_track_max"] == pytest.approx(6.0, rel=1e-12)
    assert pc["max_below_reference"] == pytest.approx(4.0, rel=1e-12)
    assert pc["max_below_reference_m"] == pytest.approx(144.0, rel=1e-12)
    assert (pc["curve_resolution"] > 0.0) == (samples > CURVE_POINTS)
    # the reference's far end (x = N + 10) is farthest from the flight: from its last
    # sample (x = N - 1, 3 units below): hypot(11, 3), on the samples or on the curve
    assert pc["hausdorff_ref_to_flown"] == pytest.approx(math.hypot(11.0, 3.0), rel=1e-9)
    assert set(pc) == set(path_comparison(a, kinematic_path(paper_result, flown[:5]), 36.0))
    above = path_comparison(a, kinematic_path(paper_result, flown * [1, 1, -1]), None)
    assert above["max_below_reference"] == pytest.approx(6.0, rel=1e-12)
    never = path_comparison(a, kinematic_path(paper_result, flown * [1, 1, 0] - [0, 0, 1]), None)
    assert never["max_below_reference"] == 0.0  # always above: nothing below


# --- tracking and translation times: which sample is compared with which --------------------


def test_tracking_compares_the_state_one_step_after_its_reference(short_flight):
    """A bank reference ramping at 0.5 deg a sample and a bank lagging it by 4 samples:
    ``state[i + 1] - ref[i]`` is 3 ramp steps (1.5 deg) everywhere; the best lag is 4
    samples (0.2 s) with no error left."""
    f = short_flight
    n = len(f.t)
    step = math.radians(0.5)
    ramp = step * np.arange(n)
    references = f.references.copy()
    references[:, 2] = ramp
    euler = f.euler_rad.copy()
    euler[:, 0] = ramp - 4 * step
    bank = dataclasses.replace(f, references=references, euler_rad=euler).tracking()["bank_deg"]
    assert bank["rms_one_step"] == pytest.approx(1.5, rel=1e-5)  # float32 storage
    assert bank["lag_s"] == pytest.approx(0.2, rel=1e-12)
    assert bank["rms_at_lag"] == pytest.approx(0.0, abs=1e-4)
    # 0.1 deg off besides: the best lag keeps that error (no lag past the series' end)
    euler[:, 0] += math.radians(0.1)
    bank = dataclasses.replace(f, references=references, euler_rad=euler).tracking()["bank_deg"]
    assert bank["rms_one_step"] == pytest.approx(1.4, rel=1e-5)
    assert bank["lag_s"] == pytest.approx(0.2, rel=1e-12)
    assert bank["rms_at_lag"] == pytest.approx(0.1, rel=1e-4)


def test_translation_time_holds_a_flag_until_the_next_sample(short_flight):
    """Uneven sample times 0, 1, 3, 6, 10, 15 s and a flag on at samples 2 and 3 only: on
    from 3 s until 10 s, 7 s (a flag shifted by one sample would give 5 s or 9 s)."""
    f = short_flight
    t = np.array([0.0, 1.0, 3.0, 6.0, 10.0, 15.0])
    for j, name in enumerate(FLIGHT_FLAGS):
        flags = np.zeros((6, len(FLIGHT_FLAGS)), dtype=bool)
        flags[2:4, j] = True
        flags[5, j] = True  # the last sample holds for no time
        times = dataclasses.replace(f, t=t, flags=flags).flag_time()
        assert times == {k: (7.0 if k == name else 0.0) for k in FLIGHT_FLAGS}


def test_translation_time_of_a_real_flight_recomputed_from_its_columns(c172p_approach):
    """The approach flight's gamma clip and throttle saturation times, recomputed from the
    references and the law's command (the clip: the gamma reference is not the demand)
    and from the throttle column (saturated: at 0 or at the profile's maximum)."""
    f = c172p_approach
    dt = np.diff(f.t)
    times = f.summary()["translation_time"]
    front = f.flags[:, FLIGHT_FLAGS.index("front_side")]
    demand = np.where(front, -f.law[:, 5], f.law[:, 5]).astype(np.float32)
    clipped = f.references[:, 1] != demand
    assert times["gamma_clipped"] == pytest.approx(float(dt[clipped[:-1]].sum()), abs=1e-9)
    assert 1.0 < times["gamma_clipped"] < f.t[-1]  # it happens, and not all the time
    throttle = f.surfaces[:, 3]
    saturated = (throttle >= f.profile.actuators.max_throttle - 1e-6) | (throttle <= 1e-6)
    assert times["throttle_saturated"] == pytest.approx(float(dt[saturated[:-1]].sum()))


# --- the V metrics' tolerance ---------------------------------------------------------------


def test_v_rise_tolerance_is_1e_9_relative():
    """A rise of half the tolerance is no rise; twice the tolerance is (1 s each)."""
    assert REL_TOL == 1e-9
    t = np.arange(5.0)
    v = np.array([0.5, 0.5 * (1 + 0.5e-9), 0.5, 0.5 * (1 + 2e-9), 0.5])
    velocity, grad = np.tile([1.0, 0, 0], (5, 1)), np.tile([-1.0, 0, 0], (5, 1))
    m = v_metrics(t, v, velocity, grad, np.zeros(5, dtype=bool))
    assert m["increase_s"] == 1.0
    assert m["increase_integral"] == pytest.approx(0.5 * (0.5e-9 + 2e-9), rel=1e-6)


# --- the bank fade of the law, off the axis -------------------------------------------------


@pytest.mark.parametrize("offset", [0.004, 0.01, 0.018, 0.03])
def test_bank_fade_off_the_axis(paper, offset):
    """Off the target axis, with the heading and elevation ``offset`` rad from the law's
    demands, the rates m = |(omega2, cos(phi2) omega3)| are below ``bank_fade``: the faded
    bank is the printed bank's unit vector blended towards wings level by c = m / bank_fade,
    ``atan2(c sin phi1, 1 - c + c cos phi1)`` (nav.control's docstring), with 0 < c < 1."""
    p = paper.control
    params = ControlParams(p.k_u, p.k_z, p.k_phi, p.rate_hz, p.u_max, "paper", p.bank_fade)
    nf = DipolarNavigationFunction.from_scenario(paper)
    printed = Controller(nf, params)
    faded = Controller(nf, dataclasses.replace(params, bank_law="faded"))
    base = (-40.0, 25.0, 10.0, 0.3, 0.0, 0.0)
    first = printed(base)
    n = (*base[:4], first.phi2_d + offset, first.phi3_d - 2 * offset)
    a, b = printed(n), faded(n)
    # the printed bank from its own rates: eq. (4b)'s phi1_d (x < 0 here: s = -1)
    c2 = math.cos(n[4])
    assert a.phi1_d == pytest.approx(math.atan2(-c2 * a.omega3, -a.omega2), rel=1e-12)
    c = math.hypot(a.omega2, c2 * a.omega3) / p.bank_fade
    if offset > 0.02:  # rates above bank_fade: no fade, the printed bank
        assert c > 1.1 and b.phi1_d == pytest.approx(a.phi1_d, rel=1e-12)
        return
    assert 0.05 < c < 0.95
    expected = math.atan2(c * math.sin(a.phi1_d), 1.0 - c + c * math.cos(a.phi1_d))
    assert b.phi1_d == pytest.approx(expected, rel=1e-12)
    assert abs(b.phi1_d) < abs(a.phi1_d)  # towards wings level
    assert b.omega1 == pytest.approx(p.k_phi[0] * (b.phi1_d - 0.3), rel=1e-12)
    assert (b.u, b.omega2, b.omega3) == (a.u, a.omega2, a.omega3)  # only the bank fades


# --- the comparison's other sections --------------------------------------------------------


def test_reference_feasibility_fractions_of_a_constructed_path(paper_result):
    """Far from the target, 1 s a sample at 36 m/unit: 10 level steps of 1 unit (36 m/s),
    10 climbing at 10 deg (beyond the c172p's 5), 8 level steps of 2 units (72 m/s, beyond
    its 55 m/s cruise). The c172p's cruise radius is 55 / min(g tan 45 / 55, 10 deg/s) m
    = 8.75 units; the two 10-deg bends over 1 and 1.5 units (radius 5.7 and 8.6) are
    tighter. Fractions of the 36-unit length: steep 10, fast 16, tight 1 + 2, any 26."""
    from dnfsim.compare.feasibility import feasibility_warning, reference_feasibility

    climb = np.array([math.cos(math.radians(10)), 0.0, -math.sin(math.radians(10))])
    steps = [np.array([1.0, 0, 0])] * 10 + [climb] * 10 + [np.array([2.0, 0, 0])] * 8
    p = np.cumsum(np.r_[[[-100.0, 50.0, 0.0]], steps], axis=0)
    kin = kinematic_path(paper_result, p)
    f = reference_feasibility(kin, load_profile("c172p"), 36.0)
    radius = 55.0 / min(9.80665 / 55.0, math.radians(10.0)) / 36.0
    assert f["min_turn_radius"] == pytest.approx(radius, rel=1e-12)
    assert 1.5 / math.radians(10) < radius  # the second bend is (just) too tight
    assert f["path_length"] == pytest.approx(36.0, rel=1e-12)
    assert f["gamma_outside_fraction"] == pytest.approx(10 / 36, rel=1e-9)
    assert f["speed_above_cruise_fraction"] == pytest.approx(16 / 36, rel=1e-9)
    assert f["turn_radius_below_min_fraction"] == pytest.approx(3 / 36, rel=1e-9)
    assert f["unflyable_fraction"] == pytest.approx(26 / 36, rel=1e-9)
    assert f["gamma_range_deg"] == pytest.approx([-7.0, 5.0])
    assert feasibility_warning(f, "c172p") is None  # no single share above one half
    faster = kinematic_path(paper_result, 2.0 * p)  # 72 m/s and more all along
    g = reference_feasibility(faster, load_profile("c172p"), 36.0)
    assert g["speed_above_cruise_fraction"] == pytest.approx(1.0, rel=1e-12)
    assert feasibility_warning(g, "c172p") == (
        "the kinematic reference is mostly unflyable by the c172p: "
        "100% of its length is faster than cruise"
    )
    # up to the capture only: a path ending in the sphere is judged up to its first sample in it
    into = kinematic_path(paper_result, np.c_[np.linspace(-20.0, 0.0, 21), np.zeros((21, 2))])
    assert reference_feasibility(into, load_profile("c172p"), 36.0)["path_length"] == 15.0


def test_start_mismatch_wraps_the_angles(paper_result):
    from dnfsim.compare.summary import start_mismatch

    a, b = np.zeros((2, 6)), np.zeros((2, 6))
    a[0] = [0.0, 0.0, 0.0, math.radians(175), math.radians(1), math.radians(-170)]
    b[0] = [3.0, 4.0, 0.0, math.radians(-175), math.radians(-2), math.radians(170)]
    ka = dataclasses.replace(paper_result, t=np.arange(2.0), state=a)
    kb = dataclasses.replace(paper_result, t=np.arange(2.0), state=b)
    m = start_mismatch(ka, kb, 36.0)
    assert m == pytest.approx({"position": 5.0, "bank_deg": 10.0, "gamma_deg": -3.0,
                               "course_deg": -20.0, "position_m": 180.0})  # fmt: skip
    assert "position_m" not in start_mismatch(ka, kb, None)


def test_wind_statistics_crab_head_and_cross_wind(short_flight):
    """Flying north (course 0) with the nose 4 deg right of it, in a wind blowing towards
    the south-east (from the north-west, (-5, 3, 0) m/s): 5 m/s on the nose, 3 m/s from
    the left."""
    from dnfsim.compare.summary import wind_statistics

    n = len(short_flight.t)
    euler = np.zeros((n, 3))
    euler[:, 2] = math.radians(4.0)
    euler[: n // 2, 2] = math.radians(-2.0)  # the first half 2 deg left
    f = dataclasses.replace(short_flight, euler_rad=euler, course_rad=np.zeros(n),
                            wind_ned_mps=np.tile([-5.0, 3.0, 0.0], (n, 1)))  # fmt: skip
    w = wind_statistics(f)
    half = n // 2
    assert w["crab_mean_abs_deg"] == pytest.approx((2.0 * half + 4.0 * (n - half)) / n)
    assert w["crab_max_abs_deg"] == pytest.approx(4.0)
    assert w["headwind_mean_mps"] == pytest.approx(5.0)
    assert w["crosswind_mean_mps"] == pytest.approx(3.0)


def test_event_matched_time_ratio():
    from dnfsim.compare.summary import _ratio

    assert _ratio({"t": 40.0}, {"t": 50.0}) == 1.25
    assert _ratio(None, {"t": 50.0}) is None and _ratio({"t": 40.0}, None) is None
    assert _ratio({"t": 0.0}, {"t": 50.0}) is None
