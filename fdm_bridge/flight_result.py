"""The result of a JSBSim closed-loop flight: time series at the guidance rate, and its summary.

Like :class:`nav.KinematicResult`, a plain data object of arrays; the MCAP writer and the
plots consume it, and :meth:`FlightResult.summary` is computed from the arrays alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fdm_bridge.guidance import FLAGS
from fdm_bridge.profile import AircraftProfile
from nav import Scenario
from nav.result import LYAPUNOV_REL_TOL, wrap

FLIGHT_STATUSES = (
    "arrived", "captured", "collision", "ground", "stall", "upset", "diverged", "timeout",
)  # fmt: skip


def capture_settings(scenario: Scenario, profile: AircraftProfile) -> tuple[float, float, float]:
    """(radius units, heading and gamma tolerances rad): the scenario's, else the profile's."""
    fl, cap = scenario.flight, profile.capture
    return (
        cap.radius if fl.capture_radius is None else fl.capture_radius,
        cap.heading_tolerance_rad
        if fl.heading_tolerance_deg is None
        else math.radians(fl.heading_tolerance_deg),
        cap.gamma_tolerance_rad
        if fl.gamma_tolerance_deg is None
        else math.radians(fl.gamma_tolerance_deg),
    )


@dataclass(frozen=True)
class FlightResult:
    """Sampled time series of one flight (row i at guidance sample ``t[i]``).

    Attributes
    ----------
    scenario, profile : what was flown, on which aircraft.
    metres_per_unit : the workspace scale used, m/unit.
    status, detail : how the flight ended (:data:`FLIGHT_STATUSES`) and why.
    t : (N,) time since the trimmed start, s.
    p_ned_m : (N, 3) position, local NED about the workspace centre, m.
    geodetic : (N, 3) [latitude rad, longitude rad, altitude above sea level m].
    h_agl_m : (N,) height above ground, m.
    euler_rad : (N, 3) [roll phi, pitch theta, yaw psi], rad.
    course_rad, gamma_rad : (N,) course over ground chi and flight-path angle, rad.
    v_ned_mps : (N, 3) velocity, NED, m/s.
    airspeed_mps : (N, 2) [true, calibrated] airspeed, m/s.
    alpha_rad, beta_rad : (N,) angle of attack, sideslip, rad.
    pqr_rps : (N, 3) body rates, rad/s.
    load_factor : (N,) normal load factor n_z, g.
    surfaces : (N, 4) normalised [aileron, elevator, rudder, throttle] commands.
    law : (N, 14) the law's command on the aircraft's state, :class:`nav.Command` order
        (u in units/s, omega, phi_d, V, grad V, x_along, u_raw, backwards).
    references : (N, 5) [course, gamma, bank (rad), airspeed (m/s), turn rate (rad/s)].
    flags : (N, 5) bool, :data:`fdm_bridge.guidance.FLAGS` order.
    clearance_obstacles : (N, m) smallest clearance to each obstacle over the guidance
        step ending at sample i, units of the workspace.
    clearance_boundary : (N,) the same for the world boundary, units.
    start_note : how the trimmed start differs from the one asked when JSBSim could not
        trim it (:attr:`fdm_bridge.Aircraft.start_note`), else ``None``.
    """

    scenario: Scenario
    profile: AircraftProfile
    metres_per_unit: float
    status: str
    detail: str
    t: np.ndarray
    p_ned_m: np.ndarray
    geodetic: np.ndarray
    h_agl_m: np.ndarray
    euler_rad: np.ndarray
    course_rad: np.ndarray
    gamma_rad: np.ndarray
    v_ned_mps: np.ndarray
    airspeed_mps: np.ndarray
    alpha_rad: np.ndarray
    beta_rad: np.ndarray
    pqr_rps: np.ndarray
    load_factor: np.ndarray
    surfaces: np.ndarray
    law: np.ndarray
    references: np.ndarray
    flags: np.ndarray
    clearance_obstacles: np.ndarray
    clearance_boundary: np.ndarray
    start_note: str | None = None

    @property
    def model(self) -> str:
        return f"jsbsim:{self.profile.name}"

    @property
    def p_units(self) -> np.ndarray:
        """(N, 3) position in workspace units."""
        return self.p_ned_m / self.metres_per_unit

    @property
    def distance_to_target(self) -> np.ndarray:
        """(N,) distance to the target, units."""
        return np.linalg.norm(self.p_units - np.asarray(self.scenario.target_ned), axis=1)

    @property
    def heading_error(self) -> np.ndarray:
        """(N,) wrapped course minus the target azimuth, rad."""
        return wrap(self.course_rad - self.scenario.target_azimuth)

    def flag_time(self) -> dict[str, float]:
        """Seconds with each translation active (a flag holds until the next sample)."""
        dt = np.diff(self.t)
        return {name: float(dt[self.flags[:-1, j]].sum()) for j, name in enumerate(FLAGS)}

    def tracking_rms(self) -> dict[str, float]:
        """RMS of flown minus demanded: the state at sample i+1 against the reference written
        at sample i (and held until i+1). ``course_deg`` is the flown course against the
        law's demanded course (no inner loop tracks it: the bank flies the turn rate), and
        ``turn_rate_dps`` the achieved course rate against the demanded one."""
        ref, dt = self.references[:-1], np.diff(self.t)
        if dt.size == 0:
            return {k: 0.0 for k in ("bank_deg", "gamma_deg", "course_deg", "airspeed_mps",
                                     "turn_rate_dps")}  # fmt: skip
        chi_dot = wrap(np.diff(self.course_rad)) / dt
        return {
            "bank_deg": _rms_deg(self.euler_rad[1:, 0] - ref[:, 2]),
            "gamma_deg": _rms_deg(self.gamma_rad[1:] - ref[:, 1]),
            "course_deg": _rms_deg(wrap(self.course_rad[1:] - ref[:, 0])),
            "airspeed_mps": float(np.sqrt(np.mean((self.airspeed_mps[1:, 0] - ref[:, 3]) ** 2))),
            "turn_rate_dps": _rms_deg(chi_dot - ref[:, 4]),
        }

    def start_summary(self) -> dict:
        """The trimmed start against the scenario's: the elevation clipped into the sustained
        flight-path range, the bank into the bank limit (``clipped`` says which), and what
        the aircraft flies at its first sample."""
        from fdm_bridge.flight import initial_condition

        asked = self.scenario.start_attitude
        initial = initial_condition(self.scenario, self.profile)
        clipped = {
            "gamma": initial.gamma_rad != asked[1],
            "bank": initial.bank_rad != wrap(np.float64(asked[0])),
        }
        return {
            "scenario_attitude_deg": np.degrees(asked).tolist(),
            "requested_gamma_deg": math.degrees(initial.gamma_rad),
            "requested_bank_deg": math.degrees(initial.bank_rad),
            "clipped": clipped,
            "trim_note": self.start_note,
            "flown_bank_deg": float(np.degrees(self.euler_rad[0, 0])),
            "flown_gamma_deg": float(np.degrees(self.gamma_rad[0])),
            "flown_course_deg": float(np.degrees(self.course_rad[0])),
            "true_airspeed_mps": float(self.airspeed_mps[0, 0]),
            "calibrated_airspeed_mps": float(self.airspeed_mps[0, 1]),
        }

    def summary(self) -> dict:
        """The ``jsbsim`` section of ``summary.json``."""
        d = self.distance_to_target
        i = int(np.argmin(d))
        radius, heading_tol, gamma_tol = capture_settings(self.scenario, self.profile)
        v = self.law[:, 7]
        env = self.profile.envelope
        return {
            "scenario": self.scenario.name,
            "model": self.model,
            "aircraft": self.profile.name,
            "status": self.status,
            "detail": self.detail,
            "t_end": float(self.t[-1]),
            "metres_per_unit": self.metres_per_unit,
            "start": self.start_summary(),
            "capture": {
                "radius": radius,
                "heading_tolerance_deg": math.degrees(heading_tol),
                "gamma_tolerance_deg": math.degrees(gamma_tol),
            },
            "closest_approach": {
                "distance": float(d[i]),
                "distance_m": float(d[i] * self.metres_per_unit),
                "t": float(self.t[i]),
                "heading_error_deg": float(np.degrees(self.heading_error[i])),
                "gamma_error_deg": float(np.degrees(self.gamma_rad[i])),
            },
            "final_distance": float(d[-1]),
            "min_clearance": {
                "obstacles": self.clearance_obstacles.min(axis=0).tolist()
                if self.clearance_obstacles.size
                else [],
                "boundary": float(self.clearance_boundary.min()),
            },
            "min_clearance_m": {
                "obstacles": (self.clearance_obstacles.min(axis=0) * self.metres_per_unit).tolist()
                if self.clearance_obstacles.size
                else [],
                "boundary": float(self.clearance_boundary.min() * self.metres_per_unit),
            },
            "lyapunov_increases": int(np.count_nonzero(v[1:] > v[:-1] * (1 + LYAPUNOV_REL_TOL))),
            "tracking_rms": self.tracking_rms(),
            "translation_time": self.flag_time(),
            "max_abs_beta_deg": float(np.degrees(np.abs(self.beta_rad).max())),
            "max_load_factor": float(self.load_factor.max()),
            "min_load_factor": float(self.load_factor.min()),
            "max_alpha_deg": float(np.degrees(self.alpha_rad.max())),
            "max_abs_bank_deg": float(np.degrees(np.abs(self.euler_rad[:, 0]).max())),
            "altitude_change_m": float(self.geodetic[-1, 2] - self.geodetic[0, 2]),
            "translations": {
                "bank": self.scenario.flight.bank,
                "speed": "u * metres_per_unit clipped to [speed_margin * min, max] airspeed",
                "reversing": "fly forward at the floor speed and keep turning",
                "front_side": "x > 0: fly -grad V (course phi3_d + pi, gamma -phi2_d)",
                "turn_rate_cap_rps": "min(g tan(max_bank) / V, max_turn_rate)",
                "gamma_range_deg": [
                    -float(np.degrees(env.max_descent_gamma_rad)),
                    float(np.degrees(env.max_climb_gamma_rad)),
                ],
            },
        }


def _rms_deg(err: np.ndarray) -> float:
    return float(np.degrees(np.sqrt(np.mean(np.asarray(err) ** 2))))
