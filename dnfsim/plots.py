"""Matplotlib figures (PNG) of results: the paper's Figs. 3-6 and the run diagnostics.

Every function takes result objects (never a simulator), so figures drawn live and figures
redrawn from a log are the same. NED positions are drawn as North, East, altitude (= -z).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import nav  # noqa: E402

# the three trajectory views standing for the paper's Figs. 3-5
VIEW_NAMES = ("Fig. 3: perspective", "Fig. 4: top view (North up)", "Fig. 5: side view")


def _sphere(ax, center_ned, radius, color, alpha):
    u, v = np.mgrid[0 : 2 * np.pi : 24j, 0 : np.pi : 12j]
    x = center_ned[0] + radius * np.cos(u) * np.sin(v)
    y = center_ned[1] + radius * np.sin(u) * np.sin(v)
    z = -center_ned[2] + radius * np.cos(v)
    ax.plot_surface(x, y, z, color=color, alpha=alpha, linewidth=0, shade=True)


def trajectory_views(
    workspace: nav.Workspace,
    target_ned: Sequence[float],
    paths: Sequence[tuple[str, np.ndarray, np.ndarray | None]],
    title: str,
) -> plt.Figure:
    """Three 3-D views of paths among the obstacles.

    Parameters
    ----------
    paths : ``(label, p_ned (N, 3) units, axis_ned (N, 3) or None)``; the body axis is drawn
        as short arrows along the path when given.
    """
    fig = plt.figure(figsize=(17, 5.6))
    ax3 = fig.add_subplot(1, 3, 1, projection="3d")
    for ob in workspace.obstacles:
        _sphere(ax3, ob.center_ned, ob.radius, "tab:red", 0.35)
    pts = np.vstack([p for _, p, _ in paths] + [workspace.centers_ned, [target_ned]])
    span = max(float(np.ptp(pts, axis=0).max()), 1.0)
    for i, (label, p, axis) in enumerate(paths):
        ax3.plot(p[:, 0], p[:, 1], -p[:, 2], color=f"C{i}", lw=1.6, label=label)
        ax3.scatter([p[0, 0]], [p[0, 1]], [-p[0, 2]], color=f"C{i}", marker="o")
        if axis is not None and len(p) > 1:
            idx = np.linspace(0, len(p) - 1, 25).astype(int)
            ax3.quiver(p[idx, 0], p[idx, 1], -p[idx, 2], axis[idx, 0], axis[idx, 1],
                       -axis[idx, 2], length=0.05 * span, color=f"C{i}", lw=0.8)  # fmt: skip
    ax3.scatter([target_ned[0]], [target_ned[1]], [-target_ned[2]], color="k", marker="*",
                s=120, label="target")  # fmt: skip
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    for ob in workspace.obstacles:
        lo = np.minimum(lo, np.asarray(ob.center_ned) - ob.radius)
        hi = np.maximum(hi, np.asarray(ob.center_ned) + ob.radius)
    mid, half = (lo + hi) / 2, (hi - lo).max() / 2 * 1.05
    ax3.set_xlim(mid[0] - half, mid[0] + half)
    ax3.set_ylim(mid[1] - half, mid[1] + half)
    ax3.set_zlim(-mid[2] - half, -mid[2] + half)
    ax3.set_box_aspect((1, 1, 1))
    ax3.view_init(elev=25.0, azim=-135.0)
    ax3.set_xlabel("North x [units]")
    ax3.set_ylabel("East y [units]")
    ax3.set_zlabel("altitude -z [units]")
    ax3.set_title(VIEW_NAMES[0])
    ax3.legend(loc="upper left", fontsize=8)
    # the two projections: (horizontal axis, vertical axis) as (column, sign) of p_ned
    for k, ((ch, sh), (cv, sv), xl, yl) in enumerate(
        (((1, 1), (0, 1), "East y [units]", "North x [units]"),
         ((0, 1), (2, -1), "North x [units]", "altitude -z [units]")), start=1):  # fmt: skip
        ax = fig.add_subplot(1, 3, k + 1)
        for ob in workspace.obstacles:
            c = np.asarray(ob.center_ned)
            ax.add_patch(plt.Circle((sh * c[ch], sv * c[cv]), ob.radius, color="tab:red",
                                    alpha=0.35))  # fmt: skip
        for i, (label, p, axis) in enumerate(paths):
            ax.plot(sh * p[:, ch], sv * p[:, cv], color=f"C{i}", lw=1.6, label=label)
            ax.plot(sh * p[0, ch], sv * p[0, cv], "o", color=f"C{i}")
            if axis is not None and len(p) > 1:
                idx = np.linspace(0, len(p) - 1, 25).astype(int)
                ax.quiver(sh * p[idx, ch], sv * p[idx, cv], sh * axis[idx, ch],
                          sv * axis[idx, cv], color=f"C{i}", width=0.003, scale=30)  # fmt: skip
        ax.plot(sh * target_ned[ch], sv * target_ned[cv], "k*", ms=12)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.set_title(VIEW_NAMES[k])
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def kinematic_rates(result: nav.KinematicResult) -> plt.Figure:
    """Fig. 6: earth-fixed rotation rates omega1..3 and the body yaw rate r."""
    fig, ax = plt.subplots(figsize=(10, 4.5))
    labels = (r"$\omega_1$ (bank)", r"$\omega_2$ (elevation)", r"$\omega_3$ (azimuth)")
    for i, label in enumerate(labels):
        ax.step(result.t, result.inputs[:, i + 1], where="post", lw=1.0, label=label)
    ax.step(result.t, result.body_rates[:, 2], where="post", color="k", lw=1.6,
            label="body yaw rate r")  # fmt: skip
    ax.set_xlabel("t [s]")
    ax.set_ylabel("rate [rad/s]")
    ax.set_title("Fig. 6: rotation rates history")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    return fig


def kinematic_diagnostics(result: nav.KinematicResult) -> plt.Figure:
    """V(t), speed u, attitude vs demand, and clearances of a kinematic run."""
    fig, axs = plt.subplots(2, 2, figsize=(13, 8), sharex=True)
    t = result.t
    ax = axs[0, 0]
    ax.semilogy(t, np.maximum(result.v, 1e-300))
    ax.set_ylabel("V [-]")
    ax.set_title("navigation function V (log scale)")
    ax = axs[0, 1]
    ax.step(t, result.inputs[:, 0], where="post", label="u (flown)")
    ax.step(t, np.clip(result.u_raw, -1e3, 1e3), where="post", lw=0.7, alpha=0.6,
            label="u of eq. (4a), clipped to +-1e3 for display")  # fmt: skip
    ax.set_ylabel("u [units/s]")
    ax.set_title("forward speed")
    ax.legend(fontsize=8)
    ax = axs[1, 0]
    err = np.degrees(result.attitude_error)
    for i, name in enumerate(("bank", "elevation", "azimuth")):
        ax.plot(t, err[:, i], label=f"{name} error")
    ax.set_ylabel("[deg]")
    ax.set_title("attitude error to the target orientation")
    ax.legend(fontsize=8)
    ax = axs[1, 1]
    for j in range(result.clearance_obstacles.shape[1]):
        ax.plot(t, result.clearance_obstacles[:, j], label=f"obstacle {j}")
    ax.plot(t, result.clearance_boundary, "k--", label="boundary")
    ax.axhline(0.0, color="r", lw=0.8)
    ax.set_ylabel("clearance [units]")
    ax.set_title("surface clearances")
    ax.legend(fontsize=8)
    for ax in axs.flat:
        ax.grid(alpha=0.3)
    for ax in axs[1]:
        ax.set_xlabel("t [s]")
    fig.suptitle(f"{result.scenario.name}: kinematic run, status {result.status}")
    fig.tight_layout()
    return fig


def body_axes(state: np.ndarray) -> np.ndarray:
    """(N, 3) body l_1 axes (J_I of eq. 2) from (N, >=6) states."""
    c2 = np.cos(state[:, 4])
    return np.column_stack(
        [np.cos(state[:, 5]) * c2, np.sin(state[:, 5]) * c2, -np.sin(state[:, 4])]
    )


def save(fig: plt.Figure, path: Path) -> Path:
    """Write a figure as PNG and release it."""
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def kinematic_figures(result: nav.KinematicResult, out_dir: str | Path) -> list[Path]:
    """All figures of a kinematic run, written to ``out_dir`` (created); returns the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    s = result.scenario
    paths = [("kinematic", result.state[:, :3], body_axes(result.state))]
    return [
        save(trajectory_views(s.workspace, s.target_ned, paths,
                              f"{s.name}: trajectory ({result.status})"),
             out / "fig3-5_trajectory.png"),
        save(kinematic_rates(result), out / "fig6_rates.png"),
        save(kinematic_diagnostics(result), out / "kinematic_diagnostics.png"),
    ]  # fmt: skip


FLAG_COLORS = {
    "speed_clipped": "tab:orange",
    "reversing": "tab:red",
    "rate_capped": "tab:purple",
    "gamma_clipped": "tab:green",
    "front_side": "tab:gray",
}


def _flag_spans(t: np.ndarray, on: np.ndarray) -> list[tuple[float, float]]:
    """(start, width) of the spans where a flag holds (until the next sample)."""
    edges = np.flatnonzero(np.diff(np.r_[0, on.astype(int), 0]))
    return [(t[a], t[min(b, len(t) - 1)] - t[a]) for a, b in zip(edges[::2], edges[1::2],
                                                               strict=True)]  # fmt: skip


def flight_tracking(flight) -> plt.Figure:
    """References vs flown: bank, flight-path angle, course, airspeed; below them one band
    per translation showing when it was active."""
    from fdm_bridge.guidance import FLAGS

    fig, axs = plt.subplots(5, 1, figsize=(12, 12), sharex=True,
                            gridspec_kw={"height_ratios": [3, 3, 3, 3, 1.6]})  # fmt: skip
    t, ref = flight.t, flight.references
    series = (
        ("bank [deg]", np.degrees(flight.euler_rad[:, 0]), np.degrees(ref[:, 2])),
        ("flight-path angle gamma [deg]", np.degrees(flight.gamma_rad), np.degrees(ref[:, 1])),
        ("course chi [deg]", np.degrees(nav.result.wrap(flight.course_rad)),
         np.degrees(nav.result.wrap(ref[:, 0]))),
        ("true airspeed [m/s]", flight.airspeed_mps[:, 0], ref[:, 3]),
    )  # fmt: skip
    for ax, (label, flown, wanted) in zip(axs, series, strict=False):
        ax.plot(t, wanted, "k--", lw=1.0, label="reference")
        ax.plot(t, flown, lw=1.4, label="flown")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axs[0].legend(loc="upper right", fontsize=8)
    bands = axs[-1]
    for j, name in enumerate(FLAGS):
        bands.broken_barh(_flag_spans(t, flight.flags[:, j]), (j - 0.4, 0.8),
                          color=FLAG_COLORS[name])  # fmt: skip
    bands.set_yticks(range(len(FLAGS)), [f.replace("_", " ") for f in FLAGS], fontsize=8)
    bands.set_ylim(-0.6, len(FLAGS) - 0.4)
    bands.invert_yaxis()
    bands.set_title("translation active", fontsize=9, loc="left")
    bands.grid(alpha=0.3, axis="x")
    bands.set_xlabel("t [s]")
    fig.suptitle(f"{flight.scenario.name} on {flight.profile.name}: references vs flown "
                 f"({flight.status})")  # fmt: skip
    fig.tight_layout()
    return fig


def flight_rates(flight) -> plt.Figure:
    """Fig. 6 for the aircraft: rates of bank, flight-path angle and course (the law's
    omega1..3 as flown) and the body yaw rate r."""
    fig, ax = plt.subplots(figsize=(10, 4.5))
    t = flight.t
    dt = np.diff(t)
    angles = (flight.euler_rad[:, 0], flight.gamma_rad, flight.course_rad)
    labels = ("bank rate", "flight-path-angle rate", "course rate")
    for angle, label in zip(angles, labels, strict=True):
        ax.plot(t[1:], nav.result.wrap(np.diff(angle)) / dt, lw=1.0, label=label)
    ax.plot(t, flight.pqr_rps[:, 2], color="k", lw=1.6, label="body yaw rate r")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("rate [rad/s]")
    ax.set_title(f"Fig. 6 on {flight.profile.name}: rotation rates history")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    return fig


def flight_surfaces(flight) -> plt.Figure:
    """Normalised surface and throttle commands, and the load factor."""
    fig, axs = plt.subplots(2, 1, figsize=(12, 6.5), sharex=True)
    for j, name in enumerate(("aileron", "elevator", "rudder", "throttle")):
        axs[0].plot(flight.t, flight.surfaces[:, j], label=name)
    axs[0].set_ylabel("command [-1..1]")
    axs[0].legend(fontsize=8, ncol=4)
    axs[1].plot(flight.t, flight.load_factor, label="n_z [g]")
    axs[1].plot(flight.t, np.degrees(flight.alpha_rad), label="alpha [deg]")
    axs[1].plot(flight.t, np.degrees(flight.beta_rad), label="beta [deg]")
    axs[1].legend(fontsize=8, ncol=3)
    axs[1].set_xlabel("t [s]")
    for ax in axs:
        ax.grid(alpha=0.3)
    fig.suptitle(f"{flight.profile.name}: inner-loop commands and aerodynamic state")
    fig.tight_layout()
    return fig


def comparison(kin: nav.KinematicResult, flight) -> plt.Figure:
    """V(t) for both, clearances of both, and the deviation of the flown path over time."""
    from dnfsim.compare import deviation

    fig, axs = plt.subplots(3, 1, figsize=(12, 10), sharex=True)
    axs[0].semilogy(kin.t, np.maximum(kin.v, 1e-300), label="kinematic")
    axs[0].semilogy(flight.t, np.maximum(flight.law[:, 7], 1e-300), label="JSBSim")
    axs[0].set_ylabel("V [-]")
    axs[0].legend(fontsize=8)
    kc = np.column_stack([kin.clearance_obstacles.min(axis=1, initial=np.inf),
                          kin.clearance_boundary])  # fmt: skip
    fc = np.column_stack([flight.clearance_obstacles.min(axis=1, initial=np.inf),
                          flight.clearance_boundary])  # fmt: skip
    axs[1].plot(kin.t, kc[:, 0], "C0", label="kinematic: nearest obstacle")
    axs[1].plot(kin.t, kc[:, 1], "C0--", label="kinematic: boundary")
    axs[1].plot(flight.t, fc[:, 0], "C1", label="JSBSim: nearest obstacle")
    axs[1].plot(flight.t, fc[:, 1], "C1--", label="JSBSim: boundary")
    axs[1].axhline(0.0, color="r", lw=0.8)
    axs[1].set_ylabel("clearance [units]")
    axs[1].legend(fontsize=8, ncol=2)
    dist, below_m = deviation(kin, flight)
    axs[2].plot(flight.t, dist, label="cross-track deviation [units]")
    axs[2].plot(
        flight.t, below_m / flight.metres_per_unit, label="below the kinematic path [units]"
    )
    axs[2].set_ylabel("[units]")
    axs[2].set_xlabel("t [s]")
    axs[2].legend(fontsize=8)
    for ax in axs:
        ax.grid(alpha=0.3)
    fig.suptitle(f"{flight.scenario.name}: kinematic twin vs {flight.profile.name} "
                 f"({kin.status} / {flight.status})")  # fmt: skip
    fig.tight_layout()
    return fig


def flight_figures(kin: nav.KinematicResult, flight, out_dir: str | Path) -> list[Path]:
    """All figures of a closed-loop run (the kinematic twin's too); returns the paths."""
    out = Path(out_dir)
    s = flight.scenario
    v = flight.v_ned_mps
    axis = v / np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-9)
    paths = [
        ("kinematic", kin.state[:, :3], body_axes(kin.state)),
        (f"JSBSim {flight.profile.name}", flight.p_units, axis),
    ]
    title = f"{s.name}: kinematic ({kin.status}) vs {flight.profile.name} ({flight.status})"
    return kinematic_figures(kin, out) + [
        save(trajectory_views(s.workspace, s.target_ned, paths, title),
             out / "compare_trajectory.png"),
        save(flight_rates(flight), out / "fig6_rates_jsbsim.png"),
        save(flight_tracking(flight), out / "flight_tracking.png"),
        save(flight_surfaces(flight), out / "flight_surfaces.png"),
        save(comparison(kin, flight), out / "compare_timeseries.png"),
    ]  # fmt: skip
