"""The summary sections a user reads, against their arrays: the flight's and the
kinematic model's ``summary.json`` sections (every key, each value recomputed from the
result's arrays), the comparison section made of the two summaries, a clipped start, the
outcome sentences, and the flight-model behaviours they report (a gust's ramp, hold and
decay; the climb table's gamma clip)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import nav
from dnfsim.compare import path_comparison
from fdm_bridge import load_profile
from fdm_bridge.flight import fly
from fdm_bridge.flight_result import FLIGHT_FLAGS, SATURATION_FLAGS
from nav.result import wrap
from nav.vmetrics import v_metrics
from tests.conftest import SCENARIOS
from tests.dnfsim.compare.test_metrics import kinematic_path

pytestmark = pytest.mark.jsbsim  # flies JSBSim (`make test-fast` leaves it out)


# --- the flight's summary.json section: its keys and values from the arrays ---------------

FLIGHT_SUMMARY_KEYS = [
    "aircraft",
    "altitude_change_m",
    "autopilot",
    "capture",
    "closest_approach.distance",
    "closest_approach.distance_m",
    "closest_approach.gamma_error_deg",
    "closest_approach.heading_error_deg",
    "closest_approach.t",
    "detail",
    "dispersion.cg_shift_m",
    "dispersion.flown",
    "dispersion.mass_factor",
    "dispersion.note",
    "dispersion.thrust_factor",
    "duration",
    "effort.bank_travel_deg",
    "effort.load_factor_p99",
    "effort.saturated_time_s",
    "effort.throttle_travel",
    "environment.gusts",
    "environment.total_wind_max_mps",
    "environment.total_wind_mean_mps",
    "environment.turbulence",
    "environment.turbulence_rms_mps.down",
    "environment.turbulence_rms_mps.east",
    "environment.turbulence_rms_mps.north",
    "environment.turbulence_severity",
    "environment.turbulence_wind_20ft_mps",
    "environment.wind_from_deg",
    "environment.wind_ned_mps",
    "environment.wind_speed_mps",
    "final_distance",
    "finish_line.fly_past_s",
    "finish_line.gamma_tolerance_deg",
    "finish_line.gate_radius",
    "finish_line.heading_tolerance_deg",
    "finish_line.radius",
    "gate",
    "law",
    "max_abs_bank_deg",
    "max_abs_beta_deg",
    "max_alpha_deg",
    "max_load_factor",
    "metres_per_unit",
    "min_clearance.boundary",
    "min_clearance.obstacles",
    "min_clearance_m.boundary",
    "min_clearance_m.obstacles",
    "min_load_factor",
    "model",
    "safety",
    "scenario",
    "sensors.enabled",
    "sensors.latency_s",
    "sensors.rms_error.airspeed_mps",
    "sensors.rms_error.bank_deg",
    "sensors.rms_error.course_deg",
    "sensors.rms_error.gamma_deg",
    "sensors.rms_error.position_m",
    "sensors.update_rate_hz",
    "start.calibrated_airspeed_mps",
    "start.clipped.bank",
    "start.clipped.gamma",
    "start.flown_bank_deg",
    "start.flown_course_deg",
    "start.flown_gamma_deg",
    "start.requested_bank_deg",
    "start.requested_gamma_deg",
    "start.scenario_attitude_deg",
    "start.trim_note",
    "start.true_airspeed_mps",
    "status",
    "t_end",
    "tracking.airspeed_mps.lag_s",
    "tracking.airspeed_mps.rms_at_lag",
    "tracking.airspeed_mps.rms_one_step",
    "tracking.bank_deg.lag_s",
    "tracking.bank_deg.rms_at_lag",
    "tracking.bank_deg.rms_one_step",
    "tracking.course_vs_law_deg.rms",
    "tracking.gamma_deg.lag_s",
    "tracking.gamma_deg.rms_at_lag",
    "tracking.gamma_deg.rms_one_step",
    "tracking.turn_rate_dps.lag_s",
    "tracking.turn_rate_dps.rms_at_lag",
    "tracking.turn_rate_dps.rms_one_step",
    "translation_time.front_side",
    "translation_time.gamma_clipped",
    "translation_time.rate_capped",
    "translation_time.reversing",
    "translation_time.speed_clipped",
    "translation_time.surface_saturated",
    "translation_time.throttle_saturated",
    "translations.bank",
    "translations.front_side",
    "translations.gamma_range_deg",
    "translations.lateral",
    "translations.reversing",
    "translations.speed",
    "translations.turn_rate_cap_rps",
    "v_metrics.increase_integral",
    "v_metrics.increase_s",
    "v_metrics.increase_while_reversing_s",
    "v_metrics.max_excursion",
    "v_metrics.mean_cos_descent",
]


def flat_keys(d: dict, prefix: str = "") -> list[str]:
    """The keys of nested dicts as dotted paths (capture and gate, None or not, as leaves)."""
    out = []
    for k, v in d.items():
        leaf = not isinstance(v, dict) or k in ("capture", "gate")
        out += [prefix + k] if leaf else flat_keys(v, f"{prefix}{k}.")
    return out


def test_flight_summary_keys_and_values_from_the_arrays(c172p_approach):
    """summary.json is an interface (the batch report, plots and users read it by name):
    its keys exactly, and its scalar values recomputed from the flight's arrays."""
    f = c172p_approach
    s = f.summary()
    assert sorted(flat_keys(s)) == sorted(FLIGHT_SUMMARY_KEYS)
    assert set(s["capture"]) == {"t", "position_error", "heading_error_deg", "gamma_error_deg",
                                 "aligned"}  # fmt: skip
    assert set(s["gate"]) == {"t", "lateral_miss", "vertical_miss", "miss", "heading_error_deg",
                              "gamma_error_deg", "aligned", "miss_m"}  # fmt: skip
    mpu = f.metres_per_unit
    assert s["t_end"] == f.t[-1] and s["metres_per_unit"] == mpu
    assert s["altitude_change_m"] == pytest.approx(f.geodetic[-1, 2] - f.geodetic[0, 2])
    assert s["max_abs_bank_deg"] == pytest.approx(np.degrees(np.abs(f.euler_rad[:, 0]).max()))
    bank_steps = np.degrees(np.abs(np.diff(np.unwrap(f.euler_rad[:, 0]))))
    assert s["effort"]["bank_travel_deg"] == pytest.approx(bank_steps.sum())
    assert s["effort"]["throttle_travel"] == pytest.approx(np.abs(np.diff(f.surfaces[:, 3])).sum())
    assert s["effort"]["load_factor_p99"] == pytest.approx(np.percentile(f.load_factor, 99))
    saturated = f.flags[:-1][:, [FLIGHT_FLAGS.index(k) for k in SATURATION_FLAGS]].any(axis=1)
    assert s["effort"]["saturated_time_s"] == pytest.approx(np.diff(f.t)[saturated].sum())
    assert 0 < s["effort"]["saturated_time_s"] <= s["t_end"]
    assert s["max_alpha_deg"] == pytest.approx(np.degrees(f.alpha_rad.max()))
    assert s["max_abs_beta_deg"] == pytest.approx(np.degrees(np.abs(f.beta_rad).max()))
    assert s["max_load_factor"] == pytest.approx(f.load_factor.max())
    assert s["min_load_factor"] == pytest.approx(f.load_factor.min())
    target = np.asarray(f.scenario.target_ned)
    assert s["final_distance"] == pytest.approx(np.linalg.norm(f.p_ned_m[-1] / mpu - target))
    obstacles = f.clearance_obstacles.min(axis=0)
    assert s["min_clearance"]["obstacles"] == pytest.approx(list(obstacles))
    assert s["min_clearance_m"]["obstacles"] == pytest.approx(list(obstacles * mpu))
    assert s["min_clearance"]["boundary"] == pytest.approx(f.clearance_boundary.min())
    assert s["min_clearance_m"]["boundary"] == pytest.approx(f.clearance_boundary.min() * mpu)
    assert s["closest_approach"]["distance_m"] == pytest.approx(
        s["closest_approach"]["distance"] * mpu
    )
    start = s["start"]
    assert start["flown_bank_deg"] == pytest.approx(math.degrees(f.euler_rad[0, 0]))
    assert start["flown_gamma_deg"] == pytest.approx(math.degrees(f.gamma_rad[0]))
    assert start["flown_course_deg"] == pytest.approx(math.degrees(f.course_rad[0]))
    assert start["true_airspeed_mps"] == pytest.approx(f.airspeed_mps[0, 0])
    assert start["calibrated_airspeed_mps"] == pytest.approx(f.airspeed_mps[0, 1])
    assert start["clipped"] == {"gamma": False, "bank": False}  # a level start, wings level
    wind = np.linalg.norm(f.wind_ned_mps, axis=1)
    env = s["environment"]
    assert env["total_wind_mean_mps"] == pytest.approx(wind.mean(), abs=1e-12)
    assert env["total_wind_max_mps"] == pytest.approx(wind.max(), abs=1e-12)
    # no sensor model: the law saw the true state (float32 rounding only)
    assert all(v < 1e-3 for v in s["sensors"]["rms_error"].values())
    assert s["sensors"]["enabled"] is False
    course_error = np.degrees(wrap(f.course_rad.astype(float) - f.references[:, 0]))
    assert s["tracking"]["course_vs_law_deg"]["rms"] == pytest.approx(
        math.sqrt(np.mean(course_error**2)), rel=1e-6
    )
    assert s["v_metrics"] == pytest.approx(
        v_metrics(f.t, f.law[:, 7], f.velocity, f.law[:, 8:11], f.reversing)
    )


def test_a_clipped_start_is_reported(c172p_approach):
    """A start asked at 30 deg of climb and 80 deg of bank: both clipped into the envelope."""
    s = c172p_approach.scenario.with_overrides(start={"attitude_deg": [80.0, 30.0, 0.0]},
                                               flight={"duration": 1.0})  # fmt: skip
    start = fly(s, load_profile("c172p")).summary()["start"]
    assert start["clipped"] == {"gamma": True, "bank": True}
    assert start["requested_bank_deg"] == pytest.approx(45.0)
    assert start["scenario_attitude_deg"] == pytest.approx([80.0, 30.0, 0.0])
    assert 0.0 < start["requested_gamma_deg"] <= 5.0
    east = s.with_overrides(start={"attitude_deg": [0.0, 2.0, 90.0]})
    assert fly(east, load_profile("c172p")).summary()["start"]["clipped"] == {
        "gamma": False,
        "bank": False,
    }


def test_tracking_of_a_flight_too_short_to_have_a_lag(short_flight):
    one = dataclasses.replace(short_flight, t=short_flight.t[:1])
    tracking = one.tracking()
    zero = {"rms_one_step": 0.0, "lag_s": 0.0, "rms_at_lag": 0.0}
    assert {k: tracking[k] for k in ("bank_deg", "gamma_deg", "airspeed_mps")} == {
        "bank_deg": zero,
        "gamma_deg": zero,
        "airspeed_mps": zero,
    }


def test_feasibility_of_a_path_at_rest_and_of_gentle_long_bends(paper_result):
    """At rest: no length, every fraction 0. Two 10-deg bends between 2-unit segments (radius
    11.5 units, wider than the c172p's 8.75): not tight."""
    from dnfsim.compare.feasibility import reference_feasibility

    c172p = load_profile("c172p")
    rest = reference_feasibility(kinematic_path(paper_result, np.tile([-100.0, 0, 0], (5, 1))),
                                 c172p, 36.0)  # fmt: skip
    assert {k: rest[k] for k in ("gamma_outside_fraction", "turn_radius_below_min_fraction",
                                 "speed_above_cruise_fraction", "unflyable_fraction",
                                 "path_length")} == dict.fromkeys(
        ("gamma_outside_fraction", "turn_radius_below_min_fraction",
         "speed_above_cruise_fraction", "unflyable_fraction", "path_length"), 0.0)  # fmt: skip
    a = math.radians(10.0)
    steps = [[2.0, 0, 0], [2 * math.cos(a), 2 * math.sin(a), 0], [2.0, 0, 0]]
    p = np.cumsum(np.r_[[[-100.0, 0.0, 0.0]], steps], axis=0)
    bends = reference_feasibility(kinematic_path(paper_result, p * 0.5), c172p, 72.0)
    assert bends["turn_radius_below_min_fraction"] == 0.0  # 1-unit steps at 72 m/unit
    # a 6-deg climb is beyond the c172p's 5-deg climb, a 6-deg descent within its 7
    a = math.radians(6.0)
    up = np.cumsum(np.r_[[[-100.0, 0.0, 0.0]], [[math.cos(a), 0.0, -math.sin(a)]] * 4], axis=0)
    assert reference_feasibility(kinematic_path(paper_result, up), c172p, 36.0)[
        "gamma_outside_fraction"] == pytest.approx(1.0)  # fmt: skip
    down = up * [1, 1, -1]
    assert reference_feasibility(kinematic_path(paper_result, down), c172p, 36.0)[
        "gamma_outside_fraction"] == 0.0  # fmt: skip


def test_the_references_turn_rate_is_the_coordinated_turn_of_the_bank_reference(c172p_approach):
    """In still air, wherever the bank reference is inside the bank limit: the turn-rate
    reference is the course rate of a coordinated turn at it, chi_dot = g tan(phi) cos(gamma)
    cos(chi - psi) / V_gh, with the aircraft's gamma, crab and horizontal ground speed."""
    f = c172p_approach
    ref = f.references.astype(float)
    inside = np.abs(ref[:, 2]) < f.profile.envelope.max_bank_rad - 1e-4
    v_gh = np.hypot(f.v_ned_mps[:, 0], f.v_ned_mps[:, 1]).astype(float)
    crab = np.cos(f.course_rad.astype(float) - f.euler_rad[:, 2])
    expected = 9.80665 * np.tan(ref[:, 2]) * np.cos(f.gamma_rad.astype(float)) * crab / v_gh
    assert inside.sum() > 0.5 * len(f.t)
    np.testing.assert_allclose(ref[inside, 4], expected[inside], rtol=2e-4, atol=1e-6)


KINEMATIC_SUMMARY_KEYS = {
    "scenario", "model", "law", "status", "detail", "t_end", "duration", "finish_line", "capture",
    "gate",
    "closest_approach", "converged", "final_position_error", "final_attitude_error_deg",
    "min_clearance", "v_metrics", "path_length", "max_abs_body_yaw_rate", "time_reversing",
    "bank_against_turn", "time_speed_capped", "samples", "wind_units", "control",
}  # fmt: skip


def test_kinematic_summary_keys_and_values_from_the_arrays(paper_result):
    r = paper_result
    s = r.summary()
    assert set(s) == KINEMATIC_SUMMARY_KEYS
    dt = np.diff(r.t)
    u = r.inputs[:-1, 0]
    assert s["samples"] == len(r.t) and s["t_end"] == r.t[-1]
    assert s["path_length"] == pytest.approx(
        sum(math.dist(a, b) for a, b in zip(r.state[:-1, :3], r.state[1:, :3], strict=True))
    )
    assert s["time_reversing"] == pytest.approx(dt[u < 0].sum()) and s["time_reversing"] > 0
    capped = dt[np.abs(r.u_raw[:-1]) > np.abs(u) + 1e-12].sum()
    assert s["time_speed_capped"] == pytest.approx(capped) and 0 < capped < r.t[-1]
    assert s["final_position_error"] == pytest.approx(np.linalg.norm(r.state[-1, :3]))
    assert s["final_attitude_error_deg"] == pytest.approx(np.degrees(r.state[-1, 3:]), abs=1e-12)
    assert s["min_clearance"]["obstacles"] == pytest.approx(list(r.clearance_obstacles.min(axis=0)))
    assert s["min_clearance"]["boundary"] == pytest.approx(r.clearance_boundary.min())
    assert s["control"] == {"bank_law": "faded", "u_max": 20.0, "k_u": r.scenario.control.k_u,
                            "rate_hz": 50.0}  # fmt: skip
    assert s["converged"] == {"converged": True, "t": r.t[-1]}
    assert s["wind_units"] == [0.0, 0.0, 0.0] and s["model"] == "kinematic"
    assert dataclasses.replace(r, law_name="").summary()["law"] == "dnf"  # the scenario's
    assert dataclasses.replace(r, law_name="mine").summary()["law"] == "mine"


def test_frechet_resolution_follows_the_longer_path(paper_result):
    """The Frechet resampling is the longer path's length / 2000: a 50-unit reference of one
    segment against a 100-unit flight of 1-unit segments, both resampled at 0.05."""
    ref = kinematic_path(paper_result, np.array([[0.0, 0, 0], [50.0, 0, 0]]))
    flown = kinematic_path(paper_result, np.c_[np.linspace(0, 100, 101), np.zeros((101, 2))])
    assert path_comparison(ref, flown, None)["frechet_resolution"] == pytest.approx(0.05)


def test_kinematic_outcome_sentences(paper, paper_result):
    cap = paper_result.summary()["capture"]
    assert paper_result.detail == (
        f"entered the 5-unit sphere at t = {cap['t']:.2f} s with heading error "
        f"{cap['heading_error_deg']:.1f} deg, gamma {cap['gamma_error_deg']:.1f} deg; converged "
        f"(paper's six states) at t = {paper_result.t[-1]:.2f} s"
    )
    short = nav.simulate(paper.with_overrides(simulation={"duration": 10.0}))
    ca = short.summary()["closest_approach"]
    e = np.degrees(short.attitude_error[-1])
    assert short.detail == (
        f"never within the 5-unit capture sphere: closest {ca['distance']:.3g} units at "
        f"t = {ca['t']:.1f} s; not converged at t = 10.0 s: position error "
        f"{short.position_error[-1]:.3g}, attitude errors [{e[0]:.1f}, {e[1]:.1f}, "
        f"{e[2]:.1f}] deg"
    )
    still = nav.simulate(paper.with_overrides(simulation={"duration": 2.0}),
                         law=lambda n: nav.Command(*([0.0] * 14)))  # fmt: skip
    assert still.detail.startswith("the vehicle did not move (path shorter than ")
    assert "in 2 s: the law's speed is 0 units/s at the start, |grad V| = 0)" in still.detail


def test_the_comparison_section_is_made_of_the_two_summaries(c172p_approach):
    from dnfsim.compare import closed_loop_summary, compare
    from dnfsim.compare.feasibility import reference_feasibility
    from dnfsim.compare.summary import start_mismatch, wind_statistics

    f = c172p_approach
    kin = nav.simulate(f.scenario)
    ks, fs = kin.summary(), f.summary()
    c = compare(kin, f)
    paths = path_comparison(kin, f, f.metres_per_unit)
    assert {k: c[k] for k in paths} == paths
    assert c["status"] == {"kinematic": kin.status, "jsbsim": f.status}
    assert c["max_altitude_below_kinematic_m"] == paths["max_below_reference_m"]
    assert c["capture_time_ratio"] == pytest.approx(fs["capture"]["t"] / ks["capture"]["t"])
    assert c["gate_time_ratio"] == (
        None if ks["gate"] is None or fs["gate"] is None else fs["gate"]["t"] / ks["gate"]["t"]
    )
    assert c["capture"] == {"kinematic": ks["capture"], "jsbsim": fs["capture"]}
    assert c["gate"] == {"kinematic": ks["gate"], "jsbsim": fs["gate"]}
    assert c["kinematic_converged"] == ks["converged"]
    lowest = {name: min(s["min_clearance"]["obstacles"] + [s["min_clearance"]["boundary"]])
              for name, s in (("kinematic", ks), ("jsbsim", fs))}  # fmt: skip
    assert c["min_clearance"] == lowest
    assert c["v_metrics"] == {"kinematic": ks["v_metrics"], "jsbsim": fs["v_metrics"]}
    assert c["reference_feasibility"] == reference_feasibility(kin, f.profile, f.metres_per_unit)
    assert c["start_mismatch"] == start_mismatch(kin, f, f.metres_per_unit)
    assert c["wind"] == wind_statistics(f)
    for key in ("tracking", "translation_time", "max_abs_beta_deg", "max_load_factor"):
        assert c[key] == fs[key], key
    whole = closed_loop_summary(kin, f)
    assert whole == {"scenario": "c172p-approach", "kinematic": ks, "jsbsim": fs,
                     "comparison": c}  # fmt: skip
    drift = dataclasses.replace(kin, model="kinematic_drift")
    with_drift = closed_loop_summary(kin, f, drift)
    assert with_drift["kinematic_drift"] == drift.summary()
    assert with_drift["comparison_drift"] == compare(drift, f) | {
        "vs_still_air_twin": path_comparison(kin, drift, f.metres_per_unit)
    }
    # the summaries a caller has are used as given, not computed again: a changed copy
    # shows in the comparison
    moved = {**ks, "capture": {**ks["capture"], "t": 2.0 * ks["capture"]["t"]}}
    given = compare(kin, f, moved, fs)
    assert given["capture"]["kinematic"] == moved["capture"]
    assert given["capture_time_ratio"] == pytest.approx(c["capture_time_ratio"] / 2.0)


def test_an_observers_rows_are_the_results_rows():
    """What a log streams (observer blocks through clearances and flight_row) is, row for
    row, the flight's result."""
    from fdm_bridge.flight import P_NED, clearances, flight_row

    s = nav.load_scenario(SCENARIOS / "c172p-approach.toml").with_overrides(
        flight={"duration": 2.0}
    )
    blocks: list[np.ndarray] = []
    f = fly(s, load_profile("c172p"), observer=blocks.append)
    samples = np.concatenate(blocks)
    assert len(samples) == len(f.t) == 41
    obs, bound = clearances(s, f.metres_per_unit, samples[:, P_NED])
    for i in (0, 1, 20, 40):
        row = flight_row(samples[i], obs[i], bound[i])
        assert set(row) == {name for name in vars(f) if isinstance(getattr(f, name), np.ndarray)
                            } - {"t"}  # fmt: skip
        for name, value in row.items():
            want = np.asarray(getattr(f, name)[i], dtype=float)
            np.testing.assert_array_equal(np.asarray(value, dtype=float), want, name)


def test_a_gust_is_flown_with_its_ramp_hold_and_decay():
    """A 4 m/s 1-cosine updraft at t = 1 s: ramp 0.5 s, hold 1 s, decay 0.5 s, in the
    flight's total wind (no turbulence): 0 before, -4 m/s down in the hold, 0 after."""
    s = nav.load_scenario(SCENARIOS / "c172p-approach.toml").with_overrides(
        environment={"gusts": [{"start_s": 1.0, "ramp_s": 0.5, "hold_s": 1.0, "decay_s": 0.5,
                                "magnitude_mps": 4.0, "direction": [0.0, 0.0, -1.0]}]},
        flight={"duration": 4.0},
    )  # fmt: skip
    f = fly(s, load_profile("c172p"))
    t, down = f.t, f.wind_ned_mps[:, 2]
    np.testing.assert_allclose(down[t < 0.95], 0.0, atol=1e-6)
    np.testing.assert_allclose(down[(t > 1.6) & (t < 2.4)], -4.0, atol=0.05)
    np.testing.assert_allclose(down[t > 3.1], 0.0, atol=1e-6)


def test_the_gamma_clip_is_the_climb_tables_at_the_flown_airspeed_bank_and_altitude(
    c172p_approach,
):
    """TECS with the c172p's measured climb table: at each table lookup (every 4th sample,
    5 Hz) the clipped gamma reference is the table's limit at that sample's calibrated
    airspeed, bank and altitude (held until the next lookup)."""
    from fdm_bridge.setup import climb_limits_of, geo_reference

    f = c172p_approach
    assert f.autopilot == "tecs" and f.profile.climb_table is not None
    limits = climb_limits_of(f.profile, "tecs")
    h_ref = geo_reference(f.scenario, f.profile, f.metres_per_unit).h_m
    clipped = f.flags[:, FLIGHT_FLAGS.index("gamma_clipped")]
    checked = banked = 0
    for i in range(0, len(f.t), 4):
        down, up = limits(max(float(f.airspeed_mps[i, 1]), 1.0), float(f.euler_rad[i, 0]),
                          h_ref - float(f.p_ned_m[i, 2]))  # fmt: skip
        for j in range(i, min(i + 4, len(f.t))):
            if clipped[j]:
                gamma = float(f.references[j, 1])
                assert min(abs(gamma - up), abs(gamma + down)) < 2e-4, (j, gamma, down, up)
                checked += 1
                banked += abs(f.euler_rad[i, 0]) > math.radians(20.0)
    assert checked > 100 and banked > 10
