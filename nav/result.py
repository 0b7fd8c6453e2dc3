"""The result of a kinematic run: time series as arrays, and the summary derived from them.

Modelled on python-control's ``TimeResponseData``: a plain data object that the MCAP
writer and the plotting code consume. Every number of :meth:`KinematicResult.summary`
is computed from the arrays, so a log that holds the arrays reproduces the summary.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nav.kinematics import body_rates
from nav.scenario import Scenario

STATUSES = ("arrived", "collision", "timeout", "diverged")
LYAPUNOV_REL_TOL = 1e-9


def wrap(a: np.ndarray) -> np.ndarray:
    """Wrap angles to (-pi, pi]."""
    w = np.remainder(np.asarray(a, dtype=float) + np.pi, 2 * np.pi) - np.pi
    return np.where(w == -np.pi, np.pi, w)


@dataclass(frozen=True)
class KinematicResult:
    """Sampled time series of one kinematic run (row i belongs to sample time ``t[i]``).

    Attributes
    ----------
    scenario : the scenario that was run.
    status : ``arrived``, ``collision``, ``timeout`` or ``diverged``.
    detail : what ended the run (e.g. ``obstacles[1]`` or ``boundary`` for a collision).
    t : (N,) sample times, s.
    state : (N, 6) n = [x, y, z (NED, units), phi1, phi2, phi3 (bank, elevation, azimuth,
        rad)]; angles are not wrapped.
    inputs : (N, 4) [u (units/s), omega1, omega2, omega3 (rad/s)] evaluated at ``t[i]`` and
        held until ``t[i+1]``.
    phi_d : (N, 3) desired angles [phi1_d, phi2_d, phi3_d], rad.
    v : (N,) navigation function V.
    grad_v : (N, 3) dV/dn1, NED, 1/units.
    u_raw : (N,) u of eq. (4a) before the speed cap, units/s.
    clearance_obstacles : (N, m) smallest surface clearance to each obstacle over the step
        that ends at sample i (row 0: at the start), units.
    clearance_boundary : (N,) the same for the world boundary, units.
    """

    scenario: Scenario
    status: str
    detail: str
    t: np.ndarray
    state: np.ndarray
    inputs: np.ndarray
    phi_d: np.ndarray
    v: np.ndarray
    grad_v: np.ndarray
    u_raw: np.ndarray
    clearance_obstacles: np.ndarray
    clearance_boundary: np.ndarray

    model = "kinematic"

    @property
    def body_rates(self) -> np.ndarray:
        """(N, 3) body rates [p, q, r], rad/s, from J2^-1 (section IV-A)."""
        return body_rates(self.state[:, 3:6], self.inputs[:, 1:4])

    @property
    def attitude_error(self) -> np.ndarray:
        """(N, 3) wrapped [bank, elevation, azimuth - psi_d] errors, rad."""
        target = np.array([0.0, 0.0, self.scenario.target_azimuth])
        return wrap(self.state[:, 3:6] - target)

    @property
    def position_error(self) -> np.ndarray:
        """(N,) distance to the target, units."""
        return np.linalg.norm(self.state[:, :3] - np.asarray(self.scenario.target_ned), axis=1)

    def summary(self) -> dict:
        """The dict written to ``summary.json`` (see README: "Outputs")."""
        dt = np.diff(self.t)
        u = self.inputs[:-1, 0]
        v = self.v
        increases = int(np.count_nonzero(v[1:] > v[:-1] * (1 + LYAPUNOV_REL_TOL)))
        min_obstacles = (
            self.clearance_obstacles.min(axis=0).tolist() if self.clearance_obstacles.size else []
        )
        return {
            "scenario": self.scenario.name,
            "model": self.model,
            "status": self.status,
            "detail": self.detail,
            "t_end": float(self.t[-1]),
            "final_position_error": float(self.position_error[-1]),
            "final_attitude_error_deg": np.degrees(self.attitude_error[-1]).tolist(),
            "min_clearance": {
                "obstacles": min_obstacles,
                "boundary": float(self.clearance_boundary.min()),
            },
            "lyapunov_increases": increases,
            "max_abs_body_yaw_rate": float(np.abs(self.body_rates[:, 2]).max()),
            "time_reversing": float(dt[u < 0].sum()),
            "time_speed_capped": float(dt[np.abs(self.u_raw[:-1]) > np.abs(u)].sum()),
            "samples": int(self.t.size),
            "control": {
                "bank_law": self.scenario.control.bank_law,
                "u_max": self.scenario.control.u_max,
                "k_u": self.scenario.control.k_u,
                "rate_hz": self.scenario.control.rate_hz,
            },
        }
