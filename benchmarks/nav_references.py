"""The plain spellings ``benchmarks/bench_nav.py`` times ``nav`` against: a straightforward
plain-float and a straightforward numpy implementation of the law of eq. (4a)/(4b), the
step of eq. (2) and the kinematic run (deliberate baselines: they repeat what ``nav``
does, the way one would first write it)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

import nav
from nav.finish import FinishLine, finish_line
from nav.monitor import capture_sentence

# --- the straightforward plain-float reference --------------------------------------------


def float_law(nf: nav.DipolarNavigationFunction, params: nav.ControlParams):
    """Eq. (3)'s gradient and eq. (4a)/(4b) on plain floats, written from the formulas:
    ``f(n: 6 floats) -> (u, w1, w2, w3, phi1_d, phi2_d, phi3_d, V, Vx, Vy, Vz, x, u_raw,
    backwards)`` (what ``nav.Controller`` returns, in its order).

    V in log space as ``nav.navfun`` documents it (the printed form loses precision for
    large k): ``a = k log gamma``, ``b = log(H G beta0)``, ``L = logaddexp(a, b)``,
    ``grad V = w_b (2 (n1 - n1d) e^(-L/k) - (V / k) grad b)``, ``w_b = e^(b - L)``.
    """
    tx, ty, tz = (float(c) for c in nf.target_ned)
    jx, jy = math.cos(nf.target_azimuth), math.sin(nf.target_azimuth)
    k, eps = nf.k, nf.eps_nh
    ws = nf.workspace
    r = ws.vehicle_radius
    beta_c = ws.radius**2 - r**2
    obstacles = [(*(float(c) for c in o.center_ned), (r + o.radius) ** 2) for o in ws.obstacles]
    u_max = math.inf if params.u_max is None else params.u_max
    k1, k2, k3 = params.k_phi

    def gradient(px, py, pz):
        dx, dy, dz = px - tx, py - ty, pz - tz
        beta = beta_c - (px * px + py * py + pz * pz)
        if beta <= 0.0:
            return 1.0, 0.0, 0.0, 0.0
        x = dx * jx + dy * jy
        h = eps + x * x
        log_b = math.log(h) + math.log(beta)
        bx = 2.0 * x * jx / h - 2.0 * px / beta
        by = 2.0 * x * jy / h - 2.0 * py / beta
        bz = -2.0 * pz / beta
        for cx, cy, cz, rr in obstacles:
            ex, ey, ez = px - cx, py - cy, pz - cz
            g = ex * ex + ey * ey + ez * ez - rr
            if g <= 0.0:
                return 1.0, 0.0, 0.0, 0.0
            log_b += math.log(g)
            bx += 2.0 * ex / g
            by += 2.0 * ey / g
            bz += 2.0 * ez / g
        gamma = dx * dx + dy * dy + dz * dz
        if gamma == 0.0:
            return 0.0, 0.0, 0.0, 0.0
        a = k * math.log(gamma)
        big, small = max(a, log_b), min(a, log_b)
        log_l = big + math.log1p(math.exp(small - big))  # logaddexp(a, b)
        v = math.exp(math.log(gamma) - log_l / k)
        w_b = math.exp(log_b - log_l)
        e_l = math.exp(-log_l / k)
        return (
            v,
            w_b * (2.0 * dx * e_l - v / k * bx),
            w_b * (2.0 * dy * e_l - v / k * by),
            w_b * (2.0 * dz * e_l - v / k * bz),
        )

    def wrap(angle):
        return math.remainder(angle, 2.0 * math.pi)

    def law(n):
        x, y, z, phi1, phi2, phi3 = n
        v, vx, vy, vz = gradient(x, y, z)
        dx, dy, dz = x - tx, y - ty, z - tz
        x_along = dx * jx + dy * jy
        s = 1.0 if x_along >= 0.0 else -1.0
        c2 = math.cos(phi2)
        proj = math.cos(phi3) * c2 * vx + math.sin(phi3) * c2 * vy - math.sin(phi2) * vz
        f1 = params.k_u * (vx * vx + vy * vy + vz * vz) + params.k_z * (dx * dx + dy * dy + dz * dz)
        u_raw = -f1 if proj >= 0.0 else f1  # eq. (4a)
        u = min(max(u_raw, -u_max), u_max)
        phi2_d = math.atan2(-s * vz, math.hypot(vx, vy))
        phi3_d = math.atan2(s * vy, s * vx)
        w2 = k2 * wrap(phi2_d - phi2)  # eq. (4b)
        w3 = k3 * wrap(phi3_d - phi3)
        phi1_d = math.atan2(s * c2 * w3, s * w2)
        if params.bank_law == "faded":
            c = min(1.0, math.hypot(w2, c2 * w3) / params.bank_fade)
            phi1_d = math.atan2(c * math.sin(phi1_d), 1.0 - c + c * math.cos(phi1_d))
        w1 = k1 * wrap(phi1_d - phi1)
        backwards = 1.0 if s > 0.0 else 0.0
        return u, w1, w2, w3, phi1_d, phi2_d, phi3_d, v, vx, vy, vz, x_along, u_raw, backwards

    return law


def float_propagate(n, u, w1, w2, w3, h):
    """Eq. (2) over ``h`` s with the inputs held, in closed form on plain floats: the angles
    are linear in t, and the position integrates the mean of cos and sin of
    ``phi3 +- phi2`` and of ``phi2`` over the step (written out here, the same closed form
    as :func:`nav.kinematics.propagate`)."""
    x, y, z, a1, a2, a3 = n
    mean = []
    for alpha, rate in ((a3 + a2, w3 + w2), (a3 - a2, w3 - w2), (a2, w2)):
        half = 0.5 * rate * h
        sinc = math.sin(half) / half if abs(half) > 1e-8 else 1.0 - half * half / 6.0
        mean.append((math.cos(alpha + half) * sinc, math.sin(alpha + half) * sinc))
    (cp, sp), (cm, sm), (_, s2) = mean
    uh = u * h
    return (x + 0.5 * uh * (cp + cm), y + 0.5 * uh * (sp + sm), z - uh * s2,
            a1 + w1 * h, a2 + w2 * h, a3 + w3 * h)  # fmt: skip


def float_clearances(a, b, obstacles):
    """Smallest clearance of the chord a -> b from each ``(cx, cy, cz, r + r_i)``."""
    ux, uy, uz = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    uu = ux * ux + uy * uy + uz * uz
    out = []
    for cx, cy, cz, rr in obstacles:
        wx, wy, wz = cx - a[0], cy - a[1], cz - a[2]
        s = min(max((wx * ux + wy * uy + wz * uz) / uu, 0.0), 1.0) if uu > 0.0 else 0.0
        ex, ey, ez = wx - s * ux, wy - s * uy, wz - s * uz
        out.append(math.sqrt(ex * ex + ey * ey + ez * ez) - rr)
    return out


def float_run(scenario: nav.Scenario) -> nav.KinematicResult:
    """The run on plain floats: the work of :func:`nav.simulate`, written plainly."""
    nf = nav.DipolarNavigationFunction.from_scenario(scenario)
    law = float_law(nf, scenario.control)
    finish = finish_line(scenario)
    ws = scenario.workspace
    rate = scenario.control.rate_hz
    h = 1.0 / rate
    n_steps = math.floor(scenario.simulation.duration * rate + 1e-9)
    obstacles = [(*(float(c) for c in o.center_ned), ws.vehicle_radius + o.radius)
                 for o in ws.obstacles]  # fmt: skip
    r_bound = ws.radius - ws.vehicle_radius
    tx, ty, tz = (float(c) for c in scenario.target_ned)
    pos_tol = scenario.simulation.position_tolerance
    ang_tol = math.radians(scenario.simulation.angle_tolerance_deg)
    psi_d = scenario.target_azimuth
    capture2 = finish.capture_radius**2
    tau = 2.0 * math.pi

    n = tuple(float(v) for v in scenario.start_state)
    clear = float_clearances(n, n, obstacles)
    clear_b = r_bound - math.sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2])
    t_, states, commands, clears, clears_b = [], [], [], [], []
    captured = failure = None
    t_capture, capture_detail = 0.0, ""
    for i in range(n_steps + 1):
        t = i / rate
        cmd = law(n)
        t_.append(t)
        states.append(n)
        commands.append(cmd)
        clears.append(clear)
        clears_b.append(clear_b)
        dx, dy, dz = n[0] - tx, n[1] - ty, n[2] - tz
        d2 = dx * dx + dy * dy + dz * dz
        if captured is None:
            if d2 <= capture2:  # the finish line: first entry, aligned?
                heading = math.remainder(n[5] - psi_d, tau)
                captured = "arrived" if finish.aligned(heading, n[4]) else "captured"
                t_capture, capture_detail = t, capture_sentence(finish, t, heading, n[4])
        elif d2 > capture2 or t - t_capture >= finish.fly_past_s - 1e-9:
            break  # flown past the capture: the one stop rule (nav.monitor)
        if math.sqrt(d2) <= pos_tol and all(
            abs(math.remainder(a, tau)) <= ang_tol for a in (n[3], n[4], n[5] - psi_d)
        ):
            break  # the paper's six-state convergence
        if i == n_steps:
            break
        nxt = float_propagate(n, *cmd[:4], h)
        if not all(math.isfinite(c) for c in nxt) or not math.isfinite(cmd[0]):
            failure = ("diverged", f"non-finite state after t = {t:.3f} s")
            break
        clear = float_clearances(n, nxt, obstacles)
        clear_b = r_bound - math.sqrt(nxt[0] * nxt[0] + nxt[1] * nxt[1] + nxt[2] * nxt[2])
        n = nxt
        hit = [j for j, c in enumerate(clear) if c <= 0.0]
        if hit or clear_b <= 0.0:
            t_.append((i + 1) / rate)
            states.append(n)
            commands.append(law(n))
            clears.append(clear)
            clears_b.append(clear_b)
            failure = failed(hit[0] if hit else None, (i + 1) / rate, captured, capture_detail)
            break
    return finished(scenario, finish, failure or (captured or "timeout", ""),
                    t_, states, commands, clears, clears_b)  # fmt: skip


def failed(hit: int | None, t: float, captured: str | None, capture_detail: str) -> tuple:
    """The status and detail of a run that hit obstacle ``hit`` (``None``: left the world)
    at ``t``, naming the capture before it as :class:`nav.monitor.FinishMonitor` does."""
    if hit is not None:
        status, detail = "collision", f"obstacles[{hit}]"
    else:
        status, detail = "boundary", f"left the world sphere at t = {t:.2f} s"
    if captured is not None:
        detail += f", after it had {capture_detail} ({captured})"
    return status, detail


def finished(scenario: nav.Scenario, finish: FinishLine, status_detail: tuple[str, str], t,
             states, commands, clears, clears_b) -> nav.KinematicResult:  # fmt: skip
    """A run's records as the :class:`nav.KinematicResult` nav.simulate returns (for a run
    that did not fail, the detail sentence of :meth:`~nav.KinematicResult.outcome_detail`)."""
    cmds = np.array(commands)
    status, detail = status_detail
    result = nav.KinematicResult(
        scenario=scenario,
        status=status,
        detail=detail,
        t=np.array(t),
        state=np.array(states),
        inputs=cmds[:, 0:4],
        phi_d=cmds[:, 4:7],
        v=cmds[:, 7],
        grad_v=cmds[:, 8:11],
        u_raw=cmds[:, 12],
        clearance_obstacles=np.array(clears).reshape(len(t), len(scenario.workspace.obstacles)),
        clearance_boundary=np.array(clears_b),
        finish=finish,
        law_name=scenario.law,
    )
    return result if detail else dataclasses.replace(result, detail=result.outcome_detail())


# --- the straightforward numpy reference --------------------------------------------------


def numpy_law(nf: nav.DipolarNavigationFunction, params: nav.ControlParams):
    """:func:`float_law` on numpy arrays (numpy over the obstacles and the three axes):
    ``f(n: (6,) array) -> (14,) array`` in the same order."""
    target = np.asarray(nf.target_ned, dtype=float)
    jid = nf.target_axis
    k, eps = nf.k, nf.eps_nh
    ws = nf.workspace
    r = ws.vehicle_radius
    beta_c = ws.radius**2 - r**2
    centers = ws.centers_ned
    rr = (r + ws.radii) ** 2
    k_phi = np.asarray(params.k_phi, dtype=float)
    u_max = np.inf if params.u_max is None else params.u_max

    def gradient(p):
        d = p - target
        beta = beta_c - p @ p
        e = p - centers
        g = np.einsum("ij,ij->i", e, e) - rr
        gamma = d @ d
        if beta <= 0.0 or np.any(g <= 0.0):
            return 1.0, np.zeros(3)
        if gamma == 0.0:
            return 0.0, np.zeros(3)
        x = d @ jid
        h = eps + x * x
        log_b = np.log(h) + np.log(beta) + np.sum(np.log(g))
        grad_b = 2.0 * x / h * jid - 2.0 * p / beta + np.sum(2.0 * e / g[:, None], axis=0)
        a = k * np.log(gamma)
        log_l = np.logaddexp(a, log_b)
        v = np.exp(np.log(gamma) - log_l / k)
        return v, np.exp(log_b - log_l) * (2.0 * d * np.exp(-log_l / k) - v / k * grad_b)

    def law(n):
        p, att = n[:3], n[3:]
        v, grad = gradient(p)
        d = p - target
        x_along = d @ jid
        s = 1.0 if x_along >= 0.0 else -1.0
        c, sn = np.cos(att), np.sin(att)
        j_i = np.array([c[2] * c[1], sn[2] * c[1], -sn[1]])  # body axis l_1, eq. (2)
        f1 = params.k_u * (grad @ grad) + params.k_z * (d @ d)
        u_raw = -f1 if j_i @ grad >= 0.0 else f1  # eq. (4a)
        u = np.clip(u_raw, -u_max, u_max)
        phi_d = np.array(
            [0.0, np.arctan2(-s * grad[2], np.hypot(grad[0], grad[1])),
             np.arctan2(s * grad[1], s * grad[0])]
        )  # fmt: skip
        w = k_phi[1:] * wrap(phi_d[1:] - att[1:])  # eq. (4b), omega2 and omega3
        phi1_d = np.arctan2(s * c[1] * w[1], s * w[0])
        if params.bank_law == "faded":
            fade = min(1.0, np.hypot(w[0], c[1] * w[1]) / params.bank_fade)
            phi1_d = np.arctan2(fade * np.sin(phi1_d), 1.0 - fade + fade * np.cos(phi1_d))
        w1 = k_phi[0] * wrap(phi1_d - att[0])
        return np.r_[u, w1, w, phi1_d, phi_d[1:], v, grad, x_along, u_raw, float(s > 0.0)]

    return law


def wrap(a):
    """Angles wrapped to [-pi, pi) on numpy arrays."""
    return np.remainder(a + np.pi, 2.0 * np.pi) - np.pi


def numpy_propagate(n: np.ndarray, v: np.ndarray, h: float) -> np.ndarray:
    """:func:`float_propagate` on numpy arrays (the same closed form)."""
    a2, a3 = n[4], n[5]
    w2, w3 = v[2], v[3]
    alpha = np.array([a3 + a2, a3 - a2, a2])
    rate = np.array([w3 + w2, w3 - w2, w2])
    half = 0.5 * rate * h
    safe = np.where(np.abs(half) > 1e-8, half, 1.0)
    sinc = np.where(np.abs(half) > 1e-8, np.sin(safe) / safe, 1.0 - half * half / 6.0)
    mean_c, mean_s = np.cos(alpha + half) * sinc, np.sin(alpha + half) * sinc
    uh = v[0] * h
    step = np.array([0.5 * uh * (mean_c[0] + mean_c[1]), 0.5 * uh * (mean_s[0] + mean_s[1]),
                     -uh * mean_s[2], v[1] * h, v[2] * h, v[3] * h])  # fmt: skip
    return n + step


def numpy_run(scenario: nav.Scenario) -> nav.KinematicResult:
    """The run with numpy arrays: the work of :func:`nav.simulate`, per step in numpy."""
    nf = nav.DipolarNavigationFunction.from_scenario(scenario)
    law = numpy_law(nf, scenario.control)
    finish = finish_line(scenario)
    ws = scenario.workspace
    rate = scenario.control.rate_hz
    h = 1.0 / rate
    n_steps = math.floor(scenario.simulation.duration * rate + 1e-9)
    centers = ws.centers_ned
    radii_sum = ws.vehicle_radius + ws.radii
    r_bound = ws.radius - ws.vehicle_radius
    target = np.asarray(scenario.target_ned, dtype=float)
    pos_tol = scenario.simulation.position_tolerance
    ang_tol = math.radians(scenario.simulation.angle_tolerance_deg)
    att_d = np.array([0.0, 0.0, scenario.target_azimuth])
    capture2 = finish.capture_radius**2

    def clearances(a, b):  # chord a -> b against every obstacle
        u = b - a
        uu = u @ u
        w = centers - a
        s = np.clip(w @ u / uu, 0.0, 1.0) if uu > 0.0 else np.zeros(len(centers))
        return np.linalg.norm(w - s[:, None] * u, axis=1) - radii_sum

    n = np.asarray(scenario.start_state, dtype=float)
    clear = clearances(n[:3], n[:3])
    clear_b = r_bound - np.linalg.norm(n[:3])
    t_, states, commands, clears, clears_b = [], [], [], [], []
    captured = failure = None
    t_capture, capture_detail = 0.0, ""
    for i in range(n_steps + 1):
        t = i / rate
        cmd = law(n)
        t_.append(t)
        states.append(n)
        commands.append(cmd)
        clears.append(clear)
        clears_b.append(clear_b)
        d = n[:3] - target
        d2 = d @ d
        if captured is None:
            if d2 <= capture2:  # the finish line: first entry, aligned?
                heading = wrap(n[5] - att_d[2])
                captured = "arrived" if finish.aligned(heading, n[4]) else "captured"
                t_capture, capture_detail = t, capture_sentence(finish, t, heading, n[4])
        elif d2 > capture2 or t - t_capture >= finish.fly_past_s - 1e-9:
            break  # flown past the capture: the one stop rule (nav.monitor)
        if np.sqrt(d2) <= pos_tol and np.all(np.abs(wrap(n[3:] - att_d)) <= ang_tol):
            break  # the paper's six-state convergence
        if i == n_steps:
            break
        nxt = numpy_propagate(n, cmd, h)
        if not np.all(np.isfinite(nxt)) or not np.isfinite(cmd[0]):
            failure = ("diverged", f"non-finite state after t = {t:.3f} s")
            break
        clear = clearances(n[:3], nxt[:3])
        clear_b = r_bound - np.linalg.norm(nxt[:3])
        n = nxt
        hit = np.flatnonzero(clear <= 0.0)
        if hit.size or clear_b <= 0.0:
            t_.append((i + 1) / rate)
            states.append(n)
            commands.append(law(n))
            clears.append(clear)
            clears_b.append(clear_b)
            failure = failed(
                int(hit[0]) if hit.size else None, (i + 1) / rate, captured, capture_detail
            )
            break
    return finished(scenario, finish, failure or (captured or "timeout", ""),
                    t_, states, commands, clears, clears_b)  # fmt: skip
