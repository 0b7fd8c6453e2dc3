"""Kinematic twin vs JSBSim flight: where and how the two differ (pure numpy)."""

from __future__ import annotations

import numpy as np

from dnfsim.compare.paths import distance_to_path
from fdm_bridge.flight_result import FlightResult
from nav import KinematicResult


def deviation(kin: KinematicResult, flight: FlightResult) -> tuple[np.ndarray, np.ndarray]:
    """Cross-track deviation (units) of the flown path from the kinematic path, and the
    height (m) the aircraft flew below the nearest kinematic point (negative: above)."""
    p_flown = flight.p_units
    dist, index = distance_to_path(p_flown, kin.state[:, :3])
    below_m = (p_flown[:, 2] - kin.state[index, 2]) * flight.metres_per_unit
    return dist, below_m


def compare(kin: KinematicResult, flight: FlightResult) -> dict:
    """The ``comparison`` section of ``summary.json``."""
    dist, below_m = deviation(kin, flight)
    mpu = flight.metres_per_unit
    ks, fs = kin.summary(), flight.summary()
    ended = {"arrived", "captured"}
    ratio = (
        fs["t_end"] / ks["t_end"] if kin.status == "arrived" and flight.status in ended else None
    )
    return {
        "status": {"kinematic": kin.status, "jsbsim": flight.status},
        "cross_track_max": float(dist.max()),
        "cross_track_rms": float(np.sqrt(np.mean(dist**2))),
        "cross_track_max_m": float(dist.max() * mpu),
        "cross_track_rms_m": float(np.sqrt(np.mean(dist**2)) * mpu),
        "arrival_time_ratio": ratio,
        "min_clearance": {
            "kinematic": min(ks["min_clearance"]["obstacles"] + [ks["min_clearance"]["boundary"]]),
            "jsbsim": min(fs["min_clearance"]["obstacles"] + [fs["min_clearance"]["boundary"]]),
        },
        "lyapunov_increases": {
            "kinematic": ks["lyapunov_increases"],
            "jsbsim": fs["lyapunov_increases"],
        },
        "tracking_rms": fs["tracking_rms"],
        "translation_time": fs["translation_time"],
        "max_abs_beta_deg": fs["max_abs_beta_deg"],
        "max_load_factor": fs["max_load_factor"],
        "max_altitude_below_kinematic_m": float(max(below_m.max(), 0.0)),
    }


def closed_loop_summary(kin: KinematicResult, flight: FlightResult) -> dict:
    """``summary.json`` of a JSBSim run: the twin's, the flight's and the comparison."""
    return {
        "scenario": flight.scenario.name,
        "kinematic": kin.summary(),
        "jsbsim": flight.summary(),
        "comparison": compare(kin, flight),
    }
