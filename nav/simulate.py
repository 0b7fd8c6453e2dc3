"""The sampled-data kinematic simulator: a law (eq. 4 by default) at a fixed rate, eq. (2)
between samples.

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
from nav.result import KinematicResult
from nav.scenario import Scenario
from nav.sensors import Sensors

Observer = Callable[[float, tuple[float, ...], Command, tuple[float, ...], float], None]


def segment_clearances(a, b, centers, radii_sum):
    """Smallest surface clearance from the chord a->b to each obstacle (plain floats)."""
    ax, ay, az = a[0], a[1], a[2]
    ux, uy, uz = b[0] - ax, b[1] - ay, b[2] - az
    uu = ux * ux + uy * uy + uz * uz
    out = []
    for (cx, cy, cz), rr in zip(centers, radii_sum, strict=True):
        wx, wy, wz = cx - ax, cy - ay, cz - az
        s = (wx * ux + wy * uy + wz * uz) / uu if uu > 0.0 else 0.0
        s = 0.0 if s < 0.0 else (1.0 if s > 1.0 else s)
        ex, ey, ez = wx - s * ux, wy - s * uy, wz - s * uz
        out.append(math.sqrt(ex * ex + ey * ey + ez * ez) - rr)
    return tuple(out)


def chord_clearances(a: np.ndarray, b: np.ndarray, centers, radii_sum) -> np.ndarray:
    """:func:`segment_clearances` of many chords at once: ``(N, 3)`` starts and ends give
    ``(N, m)`` clearances, bit for bit the scalar function's (same operations, same order)."""
    out = np.empty((len(a), len(radii_sum)))
    ax, ay, az = a[:, 0], a[:, 1], a[:, 2]
    ux, uy, uz = b[:, 0] - ax, b[:, 1] - ay, b[:, 2] - az
    uu = ux * ux + uy * uy + uz * uz
    moving = uu > 0.0
    for j, ((cx, cy, cz), rr) in enumerate(zip(centers, radii_sum, strict=True)):
        wx, wy, wz = cx - ax, cy - ay, cz - az
        s = np.divide(wx * ux + wy * uy + wz * uz, uu, out=np.zeros_like(uu), where=moving)
        s = np.minimum(np.maximum(s, 0.0), 1.0)
        ex, ey, ez = wx - s * ux, wy - s * uy, wz - s * uz
        out[:, j] = np.sqrt(ex * ex + ey * ey + ez * ez) - rr
    return out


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

    Returns
    -------
    KinematicResult. Its status is the finish line's (``arrived`` / ``captured`` at the
    first entry into the capture sphere, aligned or not) unless the run collided with an
    obstacle or the boundary during a step (``collision``), went non-finite
    (``diverged``), or never reached the sphere (``timeout``). The run goes on until the
    paper's own six-state convergence (position and every angle within the ``[simulation]``
    tolerances: :attr:`KinematicResult.converged`) or the duration.
    """
    if law is None:
        law = make_law(scenario.law, scenario)
    if finish is None:
        finish = finish_line(scenario)
    h = 1.0 / scenario.control.rate_hz
    n_steps = math.floor(scenario.simulation.duration * scenario.control.rate_hz + 1e-9)
    centers, radii_sum, r_bound = scenario.workspace.chord_geometry()
    tx, ty, tz = scenario.target_ned
    pos_tol = scenario.simulation.position_tolerance
    ang_tol = math.radians(scenario.simulation.angle_tolerance_deg)
    psi_d = scenario.target_azimuth
    capture2 = finish.capture_radius**2
    wx, wy, wz = (w * h for w in wind_units)
    drifting = any(wind_units)

    def wrapped(a: float) -> float:
        return abs(math.remainder(a, math.tau))

    n = tuple(float(v) for v in (start_state or scenario.start_state))
    clear_obs = segment_clearances(n, n, centers, radii_sum)
    clear_bound = r_bound - math.sqrt(n[0] ** 2 + n[1] ** 2 + n[2] ** 2)
    rows: list[tuple] = []
    captured: str | None = None
    failure: tuple[str, str] | None = None
    rate = scenario.control.rate_hz
    for i in range(n_steps + 1):
        t = i / rate  # not i * h: 3 * 0.1 is 0.30000000000000004
        seen = n if sensors is None else sensors(t, (*n, math.nan))[:6]
        cmd = law(seen)
        rows.append((t, n, cmd, clear_obs, clear_bound))
        if observer is not None:
            observer(t, n, cmd, clear_obs, clear_bound)
        dx, dy, dz = n[0] - tx, n[1] - ty, n[2] - tz
        if captured is None and dx * dx + dy * dy + dz * dz <= capture2:
            hdg = math.remainder(n[5] - psi_d, math.tau)
            captured = "arrived" if finish.aligned(hdg, n[4]) else "captured"
        if (
            math.sqrt(dx * dx + dy * dy + dz * dz) <= pos_tol
            and wrapped(n[3]) <= ang_tol
            and wrapped(n[4]) <= ang_tol
            and wrapped(n[5] - psi_d) <= ang_tol
        ):
            break  # the paper's six-state convergence
        if i == n_steps:
            break
        nxt = propagate(n, cmd.u, (cmd.omega1, cmd.omega2, cmd.omega3), h)
        if drifting:
            nxt = (nxt[0] + wx, nxt[1] + wy, nxt[2] + wz, *nxt[3:])
        if not all(math.isfinite(v) for v in nxt) or not math.isfinite(cmd.u):
            failure = ("diverged", f"non-finite state after t = {t:.3f} s")
            break
        clear_obs = segment_clearances(n, nxt, centers, radii_sum)
        # |p| is convex along the chord, so its maximum is at an end; the start end was
        # checked at the previous step
        clear_bound = r_bound - math.sqrt(nxt[0] ** 2 + nxt[1] ** 2 + nxt[2] ** 2)
        n = nxt
        hit = [j for j, c in enumerate(clear_obs) if c <= 0.0]
        if hit or clear_bound <= 0.0:
            t = (i + 1) / rate
            cmd = law(n if sensors is None else sensors(t, (*n, math.nan))[:6])
            rows.append((t, n, cmd, clear_obs, clear_bound))
            if observer is not None:
                observer(t, n, cmd, clear_obs, clear_bound)
            failure = ("collision", f"obstacles[{hit[0]}]" if hit else "boundary")
            break
    result = _to_result(scenario, "timeout", "", rows, len(centers), finish, model, wind_units)
    result = dataclasses.replace(result, law_name=law_name(law, scenario.law))
    status, detail = failure or (captured or "timeout", "")
    return dataclasses.replace(result, status=status, detail=detail or result.outcome_detail())


def _to_result(scenario: Scenario, status: str, detail: str, rows: list, m: int, finish,
               model: str, wind_units) -> KinematicResult:  # fmt: skip
    t = np.array([r[0] for r in rows])
    state = np.array([r[1] for r in rows])
    cmds = np.array([r[2] for r in rows])
    clear_obs = np.array([r[3] for r in rows]).reshape(len(rows), m)
    return KinematicResult(
        scenario=scenario,
        status=status,
        detail=detail,
        t=t,
        state=state,
        inputs=cmds[:, 0:4],
        phi_d=cmds[:, 4:7],
        v=cmds[:, 7],
        grad_v=cmds[:, 8:11],
        u_raw=cmds[:, 12],
        clearance_obstacles=clear_obs,
        clearance_boundary=np.array([r[4] for r in rows]),
        finish=finish,
        model=model,
        wind_units=tuple(float(w) for w in wind_units),
    )
