"""The short result table printed after a run."""

from __future__ import annotations

from collections.abc import Iterable


def _fmt(value) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_fmt(v) for v in value) + "]"
    return str(value)


def result_table(rows: Iterable[tuple[str, object]], title: str) -> str:
    """Two columns, metric and value, under a title."""
    rows = list(rows)
    width = max([len(k) for k, _ in rows] + [6])
    lines = [title, "-" * max(len(title), width + 20)]
    lines += [f"{k:<{width}}  {_fmt(v)}" for k, v in rows]
    return "\n".join(lines)


def kinematic_rows(summary: dict) -> list[tuple[str, object]]:
    """The rows shown for a kinematic summary."""
    return [
        ("status", f"{summary['status']} ({summary['detail']})"),
        ("t_end [s]", summary["t_end"]),
        ("final position error [units]", summary["final_position_error"]),
        ("final attitude error [deg]", summary["final_attitude_error_deg"]),
        ("min clearance obstacles [units]", summary["min_clearance"]["obstacles"]),
        ("min clearance boundary [units]", summary["min_clearance"]["boundary"]),
        ("capture", _event(summary["capture"])),
        ("converged (paper's six states)", _converged(summary["converged"])),
        (
            "V rising [s] / total rise",
            [summary["v_metrics"]["increase_s"], summary["v_metrics"]["increase_integral"]],
        ),
        ("max |body yaw rate r| [rad/s]", summary["max_abs_body_yaw_rate"]),
        ("time reversing (u < 0) [s]", summary["time_reversing"]),
        ("turning time [s] / share banked against the turn", _against(summary)),
    ]


def _against(summary: dict) -> list:
    """Turning time and the share of it with the bank against the turn (a negative-g turn
    for an aircraft)."""
    turn = summary["bank_against_turn"]
    return [turn["turning_time"], turn["share_against"]]


def flight_rows(flight: dict, comparison: dict) -> list[tuple[str, object]]:
    """The rows shown for a JSBSim flight and its comparison with the kinematic twin."""
    ca = flight["closest_approach"]
    tt = flight["translation_time"]
    tr = flight["tracking"]
    vm = flight["v_metrics"]
    safety = flight.get("safety")
    return [
        ("status", f"{flight['status']} ({flight['detail']})"),
        ("t_end [s]", flight["t_end"]),
        ("metres per unit", flight["metres_per_unit"]),
        *([] if safety is None else [("safety layer", _safety(safety))]),
        ("capture", _event(flight["capture"])),
        ("gate (x = 0 plane)", _gate(flight["gate"])),
        ("closest approach [units]", f"{ca['distance']:.3g} at t = {ca['t']:.1f} s"),
        ("  heading / gamma error there [deg]", [ca["heading_error_deg"], ca["gamma_error_deg"]]),
        ("min clearance obstacles [m]", flight["min_clearance_m"]["obstacles"]),
        ("min clearance boundary [m]", flight["min_clearance_m"]["boundary"]),
        ("V rising [s] (of it reversing) / total rise",
         [vm["increase_s"], vm["increase_while_reversing_s"], vm["increase_integral"]]),
        ("tracking RMS at best lag: bank / gamma [deg]",
         [tr["bank_deg"]["rms_at_lag"], tr["gamma_deg"]["rms_at_lag"]]),
        ("  airspeed [m/s], turn rate [deg/s]",
         [tr["airspeed_mps"]["rms_at_lag"], tr["turn_rate_dps"]["rms_at_lag"]]),
        ("RMS course vs the law's course [deg]", tr["course_vs_law_deg"]["rms"]),
        ("time reversing demanded [s]", tt["reversing"]),
        ("time speed / rate / gamma clipped [s]",
         [tt["speed_clipped"], tt["rate_capped"], tt["gamma_clipped"]]),
        ("time throttle / a surface saturated [s]",
         [tt["throttle_saturated"], tt["surface_saturated"]]),
        ("max |beta| [deg], max n_z [g]", [flight["max_abs_beta_deg"], flight["max_load_factor"]]),
        ("cross-track max / RMS [m]",
         [comparison["cross_track_max_m"], comparison["cross_track_rms_m"]]),
        ("capture time ratio (flown / kinematic)", comparison["capture_time_ratio"]),
        ("max altitude below kinematic path [m]", comparison["max_altitude_below_kinematic_m"]),
    ]  # fmt: skip


def _safety(safety: dict) -> str:
    """The layer's margin (and its sensors' inflation), its share of the samples, its
    take-overs and whether its premise held."""
    held = {True: "held", False: "not held", None: "not measured"}[safety.get("premise_held")]
    margin = f"margin {safety['margin']:.3g} units"
    if sensing := safety.get("sensing_inflation"):
        margin += f" (+ {sensing:.3g} for the sensors)"
    return (
        f"{safety['mode']}, {margin}: overrode "
        f"{100.0 * safety['override_share']:.1f} % of the samples "
        f"({safety['override_time_s']:.1f} s) in {safety['takeovers']} take-overs; "
        f"premise {held}"
    )


def _event(event: dict | None) -> str:
    if event is None:
        return "never"
    aligned = "aligned" if event["aligned"] else "misaligned"
    return (
        f"t = {event['t']:.1f} s, heading error {event['heading_error_deg']:.1f} deg, "
        f"gamma {event['gamma_error_deg']:.1f} deg ({aligned})"
    )


def _gate(event: dict | None) -> str:
    if event is None:
        return "never crossed near the target"
    return f"miss {event['miss']:.3g} units, " + _event(event)


def _converged(conv: dict) -> str:
    return f"at t = {conv['t']:.2f} s" if conv["converged"] else "no"


def ladder_rows(ladder: list[dict]) -> list[tuple[str, object]]:
    """One row per rung: status, time, heading error at capture, deviations."""
    rows: list[tuple[str, object]] = [
        ("rung", "status, t_end, heading error at capture, cross-track RMS to JSBSim / "
                 "from the previous rung [units]")
    ]  # fmt: skip
    for r in ladder:
        heading = r["heading_error_at_capture_deg"]
        prev = r["vs_previous"]
        at_capture = "-" if heading is None else f"{heading:.1f} deg"
        from_previous = "-" if prev is None else f"{prev['cross_track_rms']:.3g}"
        to_jsbsim = f"{r['vs_jsbsim']['cross_track_rms']:.3g}"
        rows.append((r["model"], f"{r['status']}, {r['t_end']:.1f} s, {at_capture}, "
                                 f"{to_jsbsim} / {from_previous}"))  # fmt: skip
    return rows
