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
        ("V increases (samples)", summary["lyapunov_increases"]),
        ("max |body yaw rate r| [rad/s]", summary["max_abs_body_yaw_rate"]),
        ("time reversing (u < 0) [s]", summary["time_reversing"]),
    ]
