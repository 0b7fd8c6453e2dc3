"""Figures of a closed-loop JSBSim run beside its kinematic twin."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import nav
from dnfsim.plots.common import body_axes, plt, save, trajectory_views
from dnfsim.plots.kinematic import kinematic_figures

FLAG_COLORS = {
    "speed_clipped": "tab:orange",
    "reversing": "tab:red",
    "rate_capped": "tab:purple",
    "gamma_clipped": "tab:green",
    "front_side": "tab:gray",
    "throttle_saturated": "tab:brown",
    "surface_saturated": "tab:pink",
}


def _flag_spans(t: np.ndarray, on: np.ndarray) -> list[tuple[float, float]]:
    """(start, width) of the spans where a flag holds (until the next sample)."""
    edges = np.flatnonzero(np.diff(np.r_[0, on.astype(int), 0]))
    return [(t[a], t[min(b, len(t) - 1)] - t[a]) for a, b in zip(edges[::2], edges[1::2],
                                                               strict=True)]  # fmt: skip


def flight_tracking(flight) -> plt.Figure:
    """References vs flown: bank, flight-path angle, course, airspeed; below them one band
    per translation showing when it was active."""
    from fdm_bridge.flight_result import FLIGHT_FLAGS as FLAGS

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
    dist, below = deviation(kin, flight)
    axs[2].plot(flight.t, dist, label="cross-track deviation [units]")
    axs[2].plot(flight.t, below, label="below the kinematic path [units]")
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
