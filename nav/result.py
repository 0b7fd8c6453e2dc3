"""The result of a kinematic run: time series as arrays, and the summary derived from them.

Modelled on python-control's ``TimeResponseData``: a plain data object that the MCAP
writer and the plotting code consume. Every number of :meth:`KinematicResult.summary`
is computed from the arrays, so a log that holds the arrays reproduces the summary.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from nav.control import Command
from nav.finish import FinishLine, finish_summary
from nav.kinematics import body_rates
from nav.monitor import STATUSES as ALL_STATUSES
from nav.scenario import Scenario
from nav.vmetrics import v_metrics

STATUSES = tuple(s for s in ALL_STATUSES if s not in ("ground", "stall", "upset"))
"""The statuses the kinematic model can end in (:data:`nav.monitor.STATUSES` less an
aircraft's own failures)."""
NOT_MOVED_UNITS = 1e-6
"""A run whose path is shorter than this many units "did not move" (its detail says so)."""


def wrap(a: np.ndarray) -> np.ndarray:
    """Wrap angles to (-pi, pi]."""
    w = np.remainder(np.asarray(a, dtype=float) + np.pi, 2 * np.pi) - np.pi
    return np.where(w == -np.pi, np.pi, w)


COMMAND_ARRAYS: dict[str, tuple[str, ...]] = {
    "inputs": ("u", "omega1", "omega2", "omega3"),  # eq. (4a), (4b)
    "phi_d": ("phi1_d", "phi2_d", "phi3_d"),
    "v": ("v",),  # eq. (3)
    "grad_v": ("v_x", "v_y", "v_z"),
    "u_raw": ("u_raw",),
}
"""Result array -> the :class:`~nav.control.Command` fields it holds, by name (a 1-field
entry is a 1-D array). :func:`command_arrays`, the log's rows and its reader use it."""
_COMMAND_COLUMNS = {
    attr: [Command._fields.index(f) for f in fields] for attr, fields in COMMAND_ARRAYS.items()
}


def command_arrays(commands: np.ndarray) -> dict[str, np.ndarray]:
    """The result arrays of ``commands``, an (N, len(Command._fields)) array of
    :class:`~nav.control.Command` rows (:data:`COMMAND_ARRAYS`)."""
    return {
        attr: commands[:, cols[0]] if len(cols) == 1 else commands[:, cols]
        for attr, cols in _COMMAND_COLUMNS.items()
    }


def command_row(command: Sequence[float]) -> dict[str, Any]:
    """The values of one command by result array: ``{"inputs": [u, omega1, ...], "v": V,
    ...}`` (:data:`COMMAND_ARRAYS`), the part of a log's sample row the law makes."""
    return {
        attr: command[cols[0]] if len(cols) == 1 else [command[i] for i in cols]
        for attr, cols in _COMMAND_COLUMNS.items()
    }


TURNING_RATE_RPS = 0.05  # what counts as turning in :meth:`KinematicResult.bank_against_turn`


@dataclass(frozen=True)
class KinematicResult:
    """Sampled time series of one kinematic run (row i belongs to sample time ``t[i]``).

    Attributes
    ----------
    scenario : the scenario that was run.
    status : :data:`STATUSES`: the finish line's ``arrived`` / ``captured``, or
        ``collision`` (an obstacle), ``boundary`` (left the world), ``timeout`` (never in
        the capture sphere), ``diverged``.
    detail : what ended the run (e.g. ``obstacles[1]`` for a collision).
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
    finish : the finish line the run was judged by.
    model : ``kinematic`` (the paper's model) or ``kinematic-drift`` (drifting with the
        steady wind).
    wind_units : the steady wind it drifted with, units/s NED.
    law_name : the law flown (:mod:`nav.law`; empty: the scenario's ``control.law``).
    duration : the longest it could fly, s (the run's stop rule, :mod:`nav.monitor`).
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
    finish: FinishLine = field(default_factory=FinishLine)
    model: str = "kinematic"
    wind_units: tuple[float, float, float] = (0.0, 0.0, 0.0)
    law_name: str = ""
    duration: float | None = None

    @property
    def n(self) -> np.ndarray:
        """(N, 6) the navigation state in the law's terms (the finish line's input)."""
        return self.state

    @property
    def velocity(self) -> np.ndarray:
        """(N, 3) ground velocity, units/s NED: u J_I(phi2, phi3) plus the drift."""
        c2 = np.cos(self.state[:, 4])
        axis = np.column_stack(
            [
                np.cos(self.state[:, 5]) * c2,
                np.sin(self.state[:, 5]) * c2,
                -np.sin(self.state[:, 4]),
            ]
        )
        return self.inputs[:, :1] * axis + np.asarray(self.wind_units)

    @property
    def reversing(self) -> np.ndarray:
        """(N,) bool: the law asked to move backwards (u < 0)."""
        return self.inputs[:, 0] < 0.0

    @property
    def converged(self) -> dict:
        """The paper's own result: ``{"converged", "t"}``: position and every angle within the
        ``[simulation]`` tolerances at the last sample (the run stops there)."""
        sim = self.scenario.simulation
        tol = math.radians(sim.angle_tolerance_deg)
        done = bool(
            self.position_error[-1] <= sim.position_tolerance
            and np.all(np.abs(self.attitude_error[-1]) <= tol)
        )
        return {"converged": done, "t": float(self.t[-1]) if done else None}

    def path_length(self) -> float:
        """Length of the sampled path, units."""
        return float(np.linalg.norm(np.diff(self.state[:, :3], axis=0), axis=1).sum())

    def outcome_detail(self) -> str:
        """The sentence saying how the run ended (``detail``) for a run that did not fail."""
        fs = finish_summary(self.t, self.n, self.scenario.target_ned,
                            self.scenario.target_azimuth, self.finish)  # fmt: skip
        conv = self.converged
        attitude = ", ".join(f"{a:.1f}" for a in np.degrees(self.attitude_error[-1]))
        final = (
            f"converged (paper's six states) at t = {conv['t']:.2f} s"
            if conv["converged"]
            else f"not converged at t = {self.t[-1]:.1f} s: position error "
            f"{self.position_error[-1]:.3g}, attitude errors [{attitude}] deg"
        )
        cap = fs["capture"]
        if cap is None:
            ca = fs["closest_approach"]
            if self.path_length() < NOT_MOVED_UNITS:
                return (
                    f"the vehicle did not move (path shorter than {NOT_MOVED_UNITS:g} units "
                    f"in {self.t[-1]:.0f} s: the law's speed is {abs(self.inputs[0, 0]):.2g} "
                    f"units/s at the start, |grad V| = {np.linalg.norm(self.grad_v[0]):.2g})"
                )
            return (
                f"never within the {self.finish.capture_radius:g}-unit capture sphere: "
                f"closest {ca['distance']:.3g} units at t = {ca['t']:.1f} s; {final}"
            )
        return (
            f"entered the {self.finish.capture_radius:g}-unit sphere at t = {cap['t']:.2f} s "
            f"with heading error {cap['heading_error_deg']:.1f} deg, gamma "
            f"{cap['gamma_error_deg']:.1f} deg; {final}"
        )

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

    def bank_against_turn(self, min_rate_rps: float = TURNING_RATE_RPS) -> dict:
        """How the bank sits in the turns: the time the azimuth turns faster than
        ``min_rate_rps`` (s) and the share of it in which the bank tilts the vehicle's
        ``-z`` axis (an aircraft's lift) away from the centre of the turn,
        ``sin(phi1) * omega3 < 0``: for an aircraft, a negative-g turn (the paper's bank
        law, eq. 4b, points the body's down axis at the centre)."""
        dt = np.diff(self.t)
        rate, bank = self.inputs[:-1, 3], self.state[:-1, 3]
        turning = np.abs(rate) > min_rate_rps
        against = turning & (np.sin(bank) * rate < 0.0)
        total = float(dt[turning].sum())
        return {
            "turning_time": total,
            "share_against": float(dt[against].sum()) / total if total > 0 else None,
        }

    def summary(self) -> dict:
        """The dict written to ``summary.json`` (see README: "Outputs")."""
        dt = np.diff(self.t)
        u = self.inputs[:-1, 0]
        min_obstacles = (
            self.clearance_obstacles.min(axis=0).tolist() if self.clearance_obstacles.size else []
        )
        s = self.scenario
        return {
            "scenario": s.name,
            "model": self.model,
            "law": self.law_name or s.law,
            "status": self.status,
            "detail": self.detail,
            "t_end": float(self.t[-1]),
            "duration": self.duration,
            **finish_summary(self.t, self.n, s.target_ned, s.target_azimuth, self.finish),
            "converged": self.converged,
            "final_position_error": float(self.position_error[-1]),
            "final_attitude_error_deg": np.degrees(self.attitude_error[-1]).tolist(),
            "min_clearance": {
                "obstacles": min_obstacles,
                "boundary": float(self.clearance_boundary.min()),
            },
            "v_metrics": v_metrics(self.t, self.v, self.velocity, self.grad_v, self.reversing),
            "path_length": self.path_length(),
            "max_abs_body_yaw_rate": float(np.abs(self.body_rates[:, 2]).max()),
            "time_reversing": float(dt[u < 0].sum()),
            "bank_against_turn": self.bank_against_turn(),
            "time_speed_capped": float(dt[np.abs(self.u_raw[:-1]) > np.abs(u)].sum()),
            "samples": int(self.t.size),
            "wind_units": list(self.wind_units),
            "control": {
                "bank_law": s.control.bank_law,
                "u_max": s.control.u_max,
                "k_u": s.control.k_u,
                "rate_hz": s.control.rate_hz,
            },
        }
