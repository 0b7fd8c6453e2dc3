"""Figures of a kinematic run: the paper's Figs. 3-6 and the run's diagnostics."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import nav
from dnfsim.plots import common
from dnfsim.plots.data import DEFAULT_STYLE, Ending, Style, ending, prepared


def kinematic_rates(result: nav.KinematicResult) -> common.Figure:
    """Fig. 6: earth-fixed rotation rates omega1..3 and the body yaw rate r."""
    fig, ax = common.subplots(figsize=(10, 4.5))
    labels = (r"$\omega_1$ (bank)", r"$\omega_2$ (elevation)", r"$\omega_3$ (azimuth)")
    for i, label in enumerate(labels):
        ax.step(result.t, result.inputs[:, i + 1], where="post", lw=1.0, label=label)
    ax.step(result.t, result.body_rates[:, 2], where="post", color="k", lw=1.6,
            label="body yaw rate r")  # fmt: skip
    ax.set_xlabel("t [s]")
    ax.set_ylabel("rate [rad/s]")
    ax.set_title("Fig. 6: rotation rates history")
    ax.grid(alpha=0.3)
    common.rates_legend(ax)
    fig.tight_layout()
    return fig


def kinematic_diagnostics(result: nav.KinematicResult) -> common.Figure:
    """V(t), speed u, attitude vs demand, clearances, and how the bank sits in the turns
    of a kinematic run."""
    fig, axs = common.subplots(3, 2, figsize=(13, 11), sharex=True)
    t = result.t
    color = common.model_color(result.model)
    ax = axs[0, 0]
    ax.semilogy(t, np.maximum(result.v, 1e-300), color=color)
    ax.set_ylabel("V [-]")
    ax.set_title("navigation function V (log scale)")
    ax = axs[0, 1]
    ax.step(t, result.inputs[:, 0], where="post", color=color, label="u (flown)")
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
    _bank_in_turns(axs[2, 0], axs[2, 1], result)
    for ax in axs.flat:
        ax.grid(alpha=0.3)
    for ax in axs[2]:
        ax.set_xlabel("t [s]")
    fig.suptitle(f"{result.scenario.name}: kinematic run, status {result.status}")
    fig.tight_layout()
    return fig


def _bank_in_turns(ax_bank, ax_rate, result: nav.KinematicResult) -> None:
    """The bank against the turn (shaded: the vehicle's -z axis, an aircraft's lift, tilted
    away from the turn centre), and the azimuth rate that makes the turn."""
    t, bank, rate = result.t, result.state[:, 3], result.inputs[:, 3]
    turning = np.abs(rate) > nav.result.TURNING_RATE_RPS
    against = turning & (np.sin(bank) * rate < 0.0)
    share = result.bank_against_turn()["share_against"]
    ax_bank.plot(t, np.degrees(np.remainder(bank + np.pi, 2 * np.pi) - np.pi), lw=1.0)
    ax_bank.fill_between(t, -180, 180, where=against, step="post", color="tab:red", alpha=0.15,
                         label="bank against the turn (negative g for an aircraft)")  # fmt: skip
    ax_bank.set_ylim(-180, 180)
    ax_bank.set_ylabel("bank phi1 [deg]")
    what = "no turns" if share is None else f"{100 * share:.1f} % of the turning time"
    ax_bank.set_title(f"bank in the turns: against the turn {what}")
    ax_bank.legend(fontsize=8, loc="upper right")
    ax_rate.step(t, rate, where="post", lw=1.0, label=r"$\omega_3$ (azimuth rate)")
    ax_rate.axhspan(-nav.result.TURNING_RATE_RPS, nav.result.TURNING_RATE_RPS, color="0.85",
                    label="not turning")  # fmt: skip
    ax_rate.set_ylabel("[rad/s]")
    ax_rate.set_title("the turn")
    ax_rate.legend(fontsize=8)


def kinematic_figures(
    result: nav.KinematicResult, out_dir: str | Path, style: Style = DEFAULT_STYLE
) -> list[Path]:
    """All figures of a kinematic run, written to ``out_dir`` (created); returns the paths."""
    end = ending(result, style)
    return draw_kinematic_figures(prepared(result, style), end, Path(out_dir), style)


def draw_kinematic_figures(
    result: nav.KinematicResult, end: Ending | None, out: Path, style: Style
) -> list[Path]:
    """The figures of a kinematic run already cut to the style's window (:func:`prepared`);
    ``end``: where the full run ended on a surface (:func:`ending`); ``out`` is created."""
    out.mkdir(parents=True, exist_ok=True)
    s = result.scenario
    paths = [common.Track(result.model, result.state[:, :3], common.body_axes(result.state), end)]
    title = f"{s.name}: trajectory ({result.status})"
    return [
        common.save(common.trajectory_views(s.workspace, s.target_ned, paths, title),
             out / "fig3-5_trajectory.png", style),
        common.save(kinematic_rates(result), out / "fig6_rates.png", style),
        common.save(kinematic_diagnostics(result), out / "kinematic_diagnostics.png", style),
    ]  # fmt: skip
