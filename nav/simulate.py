"""The kinematic model of eq. (2) as a vehicle of the one loop (:mod:`nav.loop`), and
:func:`simulate`, its public entry point.

The law is evaluated every ``1 / rate_hz`` seconds and held (zero-order hold); the model is
propagated exactly over the hold (:func:`nav.kinematics.propagate`). Collisions are checked
on every step's chord, not only at the samples (the step is at most ``u_max / rate_hz``
long, and the arc's sagitta over it is negligible next to that).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np

from nav.control import Command
from nav.finish import FinishLine, finish_line
from nav.kinematics import propagate
from nav.law import Law, law_name, make_law
from nav.loop import run, samples
from nav.monitor import FinishMonitor, path_clearances, segment_clearances
from nav.result import KinematicResult, command_arrays
from nav.scenario import Scenario
from nav.sensors import Sensors

Observer = Callable[[float, tuple[float, ...], Command, tuple[float, ...], float], None]


class KinematicVehicle:
    """Eq. (2) under the held command, drifting with a steady wind (units/s); keeps its
    samples as ``(t, n, command)`` rows."""

    def __init__(self, scenario: Scenario, n0, wind_units, observer: Observer | None):
        self.rate = scenario.control.rate_hz
        self.h = 1.0 / self.rate
        self.n = tuple(float(v) for v in n0)
        self.rows: list[tuple] = []
        self.divergence = ""
        self._wind = tuple(w * self.h for w in wind_units)
        self._drifting = any(wind_units)
        self._observer = observer
        self._geometry = scenario.workspace.chord_geometry()
        self._prev: tuple | None = None
        sim = scenario.simulation
        self._pos_tol = sim.position_tolerance
        self._ang_tol = math.radians(sim.angle_tolerance_deg)
        self._target = scenario.target_ned
        self._psi_d = scenario.target_azimuth

    def sample(self, i: int):
        if self.divergence:
            return None
        return i / self.rate, self.n, math.nan  # i / rate, not i * h: 3 * 0.1 != 0.3

    def command(self, t: float, n: tuple, cmd: Command, seen) -> None:
        self.cmd = cmd
        self.rows.append((t, n, cmd))
        if self._observer is not None:
            centers, radii_sum, r_bound = self._geometry
            clear_obs = segment_clearances(self._prev or n, n, centers, radii_sum)
            clear_bound = r_bound - math.sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2])
            self._observer(t, n, cmd, clear_obs, clear_bound)
            self._prev = n

    def failure(self, t: float) -> None:
        return None

    def done(self, t: float, n: tuple) -> bool:
        """The paper's six-state convergence: position and every angle within the
        ``[simulation]`` tolerances."""
        tx, ty, tz = self._target
        dx, dy, dz = n[0] - tx, n[1] - ty, n[2] - tz
        tol = self._ang_tol
        return (
            math.sqrt(dx * dx + dy * dy + dz * dz) <= self._pos_tol
            and abs(math.remainder(n[3], math.tau)) <= tol
            and abs(math.remainder(n[4], math.tau)) <= tol
            and abs(math.remainder(n[5] - self._psi_d, math.tau)) <= tol
        )

    def advance(self, t: float) -> None:
        cmd, n = self.cmd, self.n
        nxt = propagate(n, cmd.u, (cmd.omega1, cmd.omega2, cmd.omega3), self.h)
        if self._drifting:
            wx, wy, wz = self._wind
            nxt = (nxt[0] + wx, nxt[1] + wy, nxt[2] + wz, *nxt[3:])
        if not all(math.isfinite(v) for v in nxt) or not math.isfinite(cmd.u):
            self.divergence = f"non-finite state after t = {t:.3f} s"
        self.n = nxt


def simulate(
    scenario: Scenario,
    observer: Observer | None = None,
    *,
    law: Law | None = None,
    finish: FinishLine | None = None,
    wind_units: tuple[float, float, float] = (0.0, 0.0, 0.0),
    sensors: Sensors | None = None,
    start_state: tuple[float, ...] | None = None,
    model: str = "kinematic",
    duration: float | None = None,
) -> KinematicResult:
    """Run the kinematic model of eq. (2) under a law (eq. 4 by default) from the start.

    Parameters
    ----------
    scenario : what to run.
    observer : called at every sample as
        ``observer(t, n, command, clearance_obstacles, clearance_boundary)`` (e.g. a
        streaming logger); it must not modify anything.
    law : the law, a callable ``n -> Command`` (default: the scenario's ``control.law``).
    finish : the finish line (default: the scenario's, :func:`nav.finish.finish_line`).
    wind_units : a steady wind the vehicle drifts with, units/s NED (the air-mass
        kinematic model: ground velocity = u J_I + wind); zero: the paper's model.
    sensors : what the law sees (:class:`nav.sensors.Sensors`); ``None``: the true state.
    start_state : ``n(0)`` instead of the scenario's start (a twin started where an
        aircraft's trimmed start is).
    model : the model's name in results and logs.
    duration : how long it may fly, s (default: ``[simulation] duration``; a run with an
        aircraft gives every model the flight's).

    Returns
    -------
    KinematicResult. Its status is the finish monitor's (:mod:`nav.monitor`): ``arrived`` /
    ``captured`` at the first entry into the capture sphere (aligned or not), unless the
    run hit an obstacle (``collision``), left the world (``boundary``), went non-finite
    (``diverged``) or never reached the sphere (``timeout``). After a capture it flies on
    until it leaves the sphere again (at most ``fly_past_s``), or until the paper's own
    six-state convergence (position and every angle within the ``[simulation]``
    tolerances: :attr:`KinematicResult.converged`), whichever is first.
    """
    if law is None:
        law = make_law(scenario.law, scenario)
    if finish is None:
        finish = finish_line(scenario)
    if duration is None:
        duration = scenario.simulation.duration
    vehicle = KinematicVehicle(scenario, start_state or scenario.start_state, wind_units,
                               observer)  # fmt: skip
    geometry = scenario.workspace.chord_geometry()
    monitor = FinishMonitor(finish, scenario.target_ned, scenario.target_azimuth, geometry,
                            duration)  # fmt: skip
    run(vehicle, law, monitor, sensors, samples(duration, vehicle.rate))
    result = _to_result(scenario, vehicle.rows, geometry, finish, model, wind_units, duration)
    result = dataclasses.replace(result, law_name=law_name(law, scenario.law))
    detail = monitor.detail if monitor.failed else result.outcome_detail()
    return dataclasses.replace(result, status=monitor.status, detail=detail)


def _to_result(scenario: Scenario, rows: list, geometry, finish, model: str, wind_units,
               duration: float) -> KinematicResult:  # fmt: skip
    t = np.array([r[0] for r in rows])
    state = np.array([r[1] for r in rows])
    cmds = np.array([r[2] for r in rows])
    clear_obs, clear_bound = path_clearances(geometry, state[:, :3])
    return KinematicResult(
        scenario=scenario,
        status="timeout",
        detail="",
        t=t,
        state=state,
        **command_arrays(cmds),
        clearance_obstacles=clear_obs.reshape(len(rows), len(geometry[1])),
        clearance_boundary=clear_bound,
        finish=finish,
        model=model,
        wind_units=tuple(float(w) for w in wind_units),
        duration=duration,
    )
