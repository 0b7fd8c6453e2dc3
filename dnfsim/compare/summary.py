"""Two runs of one scenario, model against model: where and how they differ (pure numpy).

Every model is judged by the same finish line (:mod:`nav.finish`), so the times compared
are event-matched: capture to capture, gate to gate. Paths are compared as point sets
(the one-sided nearest-point cross-track, the symmetric Hausdorff distance), as curves
(discrete Frechet, arc-length aligned) and in time (time aligned):
:func:`dnfsim.compare.paths.path_metrics`.
"""

from __future__ import annotations

import numpy as np

from dnfsim.compare.aligned import aligned_time
from dnfsim.compare.crosstrack import distance_to_path
from dnfsim.compare.feasibility import reference_feasibility
from dnfsim.compare.paths import nearest_and_path_metrics, path_metrics
from dnfsim.compare.polyline import arc_length
from fdm_bridge.flight_result import FlightResult
from nav import KinematicResult
from nav.result import wrap

Result = KinematicResult | FlightResult


def positions(result: Result) -> np.ndarray:
    """(N, 3) the path in workspace units: a flight's ``p_units`` (not the six columns of
    its ``n``, built afresh on each call), a kinematic run's state's first three."""
    return result.p_units if isinstance(result, FlightResult) else result.n[:, :3]


def deviation(reference: Result, flown: Result) -> tuple[np.ndarray, np.ndarray]:
    """Cross-track deviation (units) of ``flown``'s path from ``reference``'s (each flown
    sample to the nearest reference segment), and the height (units) it flew below the
    nearest reference point (negative: above)."""
    p_flown, p_ref = positions(flown), positions(reference)
    dist, index = distance_to_path(p_flown, p_ref)
    return dist, p_flown[:, 2] - p_ref[index, 2]


def cross_track(reference: Result, flown: Result, mpu: float | None) -> dict:
    """The one-sided cross-track deviation of ``flown`` from ``reference``: max and RMS in
    units (and metres)."""
    dist, _ = deviation(reference, flown)
    out = {
        "cross_track_max": float(dist.max()),
        "cross_track_rms": float(np.sqrt(np.mean(dist**2))),
    }
    if mpu:
        out |= {f"{k}_m": v * mpu for k, v in list(out.items())}
    return out


FRECHET_SAMPLES = 2000  # arc-length resampling of the longer path for the Frechet distance
CURVE_POINTS = 20_000  # longer paths are compared as curves at this many points


def along(path: np.ndarray, points: int, s: np.ndarray) -> np.ndarray:
    """``path`` interpolated at ``points`` equally spaced arc lengths (the same curve within
    the sagitta of the new spacing); ``s`` its :func:`arc_length`."""
    at = np.linspace(0.0, s[-1], points)
    return np.column_stack([np.interp(at, s, path[:, k]) for k in range(path.shape[1])])


def path_comparison(reference: Result, flown: Result, mpu: float | None) -> dict:
    """How far ``flown``'s path lies from ``reference``'s, over both whole runs, in units
    (and metres): :func:`dnfsim.compare.paths.path_metrics` (the one-sided cross-track,
    the symmetric Hausdorff distance, the discrete Frechet distance on paths resampled to
    ``length / FRECHET_SAMPLES``, arc-length and time aligned deviations) and the height
    flown below the reference. A path of more than :data:`CURVE_POINTS` samples (a long
    flight) is compared as a curve (Hausdorff, Frechet, arc-length aligned) at that many
    points along its length, ``curve_resolution`` apart; the cross-track and the
    time-aligned deviation always use every sample."""
    p_ref, p_flown = positions(reference), positions(flown)
    s_ref, s_flown = arc_length(p_ref), arc_length(p_flown)
    length = max(float(s_ref[-1]), float(s_flown[-1]), 1e-9)
    if max(len(p_ref), len(p_flown)) <= CURVE_POINTS:
        out, nearest = nearest_and_path_metrics(reference.t, p_ref, flown.t, p_flown,
                                                max_spacing=length / FRECHET_SAMPLES)  # fmt: skip
        out["curve_resolution"] = 0.0
        below = p_flown[:, 2] - p_ref[nearest, 2]  # deviation()'s, from the same search
    else:
        a = along(p_ref, min(len(p_ref), CURVE_POINTS), s_ref)
        b = along(p_flown, min(len(p_flown), CURVE_POINTS), s_flown)
        out = path_metrics(np.linspace(0, 1, len(a)), a, np.linspace(0, 1, len(b)), b,
                           max_spacing=length / FRECHET_SAMPLES)  # fmt: skip
        cross, nearest = distance_to_path(p_flown, p_ref)
        below = p_flown[:, 2] - p_ref[nearest, 2]  # deviation()'s, without a second search
        timed = aligned_time(reference.t, p_ref, flown.t, p_flown)
        out |= {
            "cross_track_max": float(cross.max()),
            "cross_track_rms": float(np.sqrt(np.mean(cross**2))),
            "aligned_time_max": timed.max,
            "aligned_time_rms": timed.rms,
            "curve_resolution": length / CURVE_POINTS,
        }
    out["max_below_reference"] = float(max(below.max(), 0.0))
    if mpu:
        out |= {f"{k}_m": v * mpu for k, v in list(out.items())}
    return {k: float(v) for k, v in out.items()}


def _ratio(a: dict | None, b: dict | None) -> float | None:
    """``b["t"] / a["t"]`` when both events happened (an event-matched time ratio)."""
    if a is None or b is None or a["t"] <= 0.0:
        return None
    return b["t"] / a["t"]


def start_mismatch(reference: Result, flown: Result, mpu: float | None) -> dict:
    """The difference between the two runs' first samples: position (units, m) and bank,
    elevation / flight-path angle and azimuth / course (deg, flown minus reference)."""
    a, b = reference.n[0], flown.n[0]
    gap = float(np.linalg.norm(b[:3] - a[:3]))
    angles = np.degrees(wrap(b[3:] - a[3:]))
    out = {
        "position": gap,
        "bank_deg": float(angles[0]),
        "gamma_deg": float(angles[1]),
        "course_deg": float(angles[2]),
    }
    if mpu:
        out["position_m"] = gap * mpu
    return out


def wind_statistics(flight: FlightResult) -> dict:
    """Crab and drift: the heading minus the course (deg, mean |.| and max |.|), and the
    mean head-wind and cross-wind components along the ground track (m/s, head-wind
    positive against the motion, cross-wind positive from the left)."""
    crab = np.degrees(wrap(flight.euler_rad[:, 2] - flight.course_rad))
    chi = flight.course_rad
    w = flight.wind_ned_mps
    along = w[:, 0] * np.cos(chi) + w[:, 1] * np.sin(chi)
    across = -w[:, 0] * np.sin(chi) + w[:, 1] * np.cos(chi)
    return {
        "crab_mean_abs_deg": float(np.mean(np.abs(crab))),
        "crab_max_abs_deg": float(np.max(np.abs(crab))),
        "headwind_mean_mps": float(-np.mean(along)),
        "crosswind_mean_mps": float(np.mean(across)),
    }


def compare(
    kin: KinematicResult,
    flight: FlightResult,
    kin_summary: dict | None = None,
    flight_summary: dict | None = None,
) -> dict:
    """The ``comparison`` section of ``summary.json``: the twin against the flight (the
    JSBSim flight, or a point-mass rung: the sections are named by its kind).
    ``kin_summary``, ``flight_summary``: the two results' ``summary()`` where the caller
    has them already (computed here otherwise)."""
    ks = kin.summary() if kin_summary is None else kin_summary
    fs = flight.summary() if flight_summary is None else flight_summary
    mpu = flight.metres_per_unit
    k = flight.kind

    def lowest(s: dict) -> float:
        return min(s["min_clearance"]["obstacles"] + [s["min_clearance"]["boundary"]])

    paths = path_comparison(kin, flight, mpu)
    return {
        "status": {"kinematic": kin.status, k: flight.status},
        **paths,
        "max_altitude_below_kinematic_m": paths["max_below_reference_m"],
        "capture_time_ratio": _ratio(ks["capture"], fs["capture"]),
        "gate_time_ratio": _ratio(ks["gate"], fs["gate"]),
        "capture": {"kinematic": ks["capture"], k: fs["capture"]},
        "gate": {"kinematic": ks["gate"], k: fs["gate"]},
        "kinematic_converged": ks["converged"],
        "min_clearance": {"kinematic": lowest(ks), k: lowest(fs)},
        "v_metrics": {"kinematic": ks["v_metrics"], k: fs["v_metrics"]},
        "reference_feasibility": reference_feasibility(kin, flight.profile, mpu),
        "start_mismatch": start_mismatch(kin, flight, mpu),
        "wind": wind_statistics(flight),
        "tracking": fs["tracking"],
        "translation_time": fs["translation_time"],
        "max_abs_beta_deg": fs["max_abs_beta_deg"],
        "max_load_factor": fs["max_load_factor"],
    }


def closed_loop_summary(
    kin: KinematicResult, flight: FlightResult, drift: KinematicResult | None = None
) -> dict:
    """``summary.json`` of a flight: the twin's, the flight's (named by its kind: ``jsbsim``,
    ``envelope``, ``reduced``) and the comparison (and, in steady wind, the drifting twin's
    with its comparison to the flight)."""
    ks, fs = kin.summary(), flight.summary()  # each once: the sections and the comparisons
    out = {
        "scenario": flight.scenario.name,
        "kinematic": ks,
        flight.kind: fs,
        "comparison": compare(kin, flight, ks, fs),
    }
    if drift is not None:
        ds = drift.summary()
        out["kinematic_drift"] = ds
        out["comparison_drift"] = compare(drift, flight, ds, fs) | {
            "vs_still_air_twin": path_comparison(kin, drift, flight.metres_per_unit)
        }
    return out
