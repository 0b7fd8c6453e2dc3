"""Figures of the assumption ladder: the rungs' paths, the waterfall of deviations, and the
identified reduced model against the JSBSim manoeuvres it was fitted to."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from dnfsim.plots.common import (
    Figure,
    Track,
    model_color,
    save,
    subplots,
    trajectory_views,
)
from dnfsim.plots.data import DEFAULT_STYLE, Ending, Style, ending, prepared


def ladder_paths(results: list, title: str, ends: list[Ending | None] | None = None) -> Figure:
    """The rungs' paths in the paper's three views (rung order); ``ends``: where each ended
    on a surface (:func:`dnfsim.plots.data.ending` of the full runs)."""
    s = results[0].scenario
    ends = ends or [None] * len(results)
    paths = [Track(r.model, r.n[:, :3], None, e) for r, e in zip(results, ends, strict=True)]
    return trajectory_views(s.workspace, s.target_ned, paths, title)


def ladder_waterfall(ladder: list[dict], aircraft: str) -> Figure:
    """How much of the kinematic-to-JSBSim deviation each rung adds: the cross-track RMS of
    each rung's path from the previous rung's (bars stacked into a waterfall), beside each
    rung's distance from the JSBSim flight; the status of each rung on top. Each bar in
    its rung's colour (:func:`dnfsim.plots.common.model_color`); a rung where the outcome
    changes is edged in red and hatched."""
    fig, axs = subplots(1, 2, figsize=(13, 4.8))
    names = [row["model"] for row in ladder]
    steps = [0.0] + [row["vs_previous"]["cross_track_rms"] for row in ladder[1:]]
    bottom = np.r_[0.0, np.cumsum(steps)[:-1]]
    colors = [model_color(name) for name in names]
    changed = [False] + [row["status"] != ladder[i]["status"] for i, row in enumerate(ladder[1:])]
    bars = axs[0].bar(names, steps, bottom=bottom, color=colors)
    for bar, change in zip(bars, changed, strict=True):
        if change:
            bar.set(edgecolor="tab:red", linewidth=2.0, hatch="//")
    for i, row in enumerate(ladder):
        axs[0].text(i, bottom[i] + steps[i], row["status"], ha="center", va="bottom", fontsize=8)
    axs[0].set_ylabel("cross-track RMS from the previous rung [units]")
    axs[0].set_title("what each rung adds (red, hatched: the outcome changes there)", fontsize=10)
    to_jsbsim = [row["vs_jsbsim"]["cross_track_rms"] for row in ladder]
    axs[1].bar(names, to_jsbsim, color=colors)
    axs[1].set_ylabel(f"cross-track RMS of the {aircraft} flight from the rung [units]")
    axs[1].set_title("how well each rung predicts the JSBSim flight", fontsize=10)
    for ax in axs:
        ax.grid(alpha=0.3, axis="y")
        ax.tick_params(axis="x", labelsize=8)
    fig.tight_layout()
    return fig


def identification(flown, model: dict, aircraft: str, residuals: dict, energy) -> Figure:
    """The reduced model (dashed) against JSBSim (solid) on each identification manoeuvre
    (``model[name]`` is the model's (N, 4) [bank, gamma, airspeed, course change]; ``flown``
    a :class:`dnfsim.ladder.identify.Flown`), and the drag polar on the trims."""
    rows = (
        ("bank", 0, "bank [deg]", np.degrees),
        ("bank_sweep", 0, "bank [deg]", np.degrees),
        ("gamma", 1, "gamma [deg]", np.degrees),
        ("airspeed", 2, "true airspeed [m/s]", None),
        ("turn", 3, "course change [deg]", np.degrees),
    )
    responses = flown.responses
    jsbsim, reduced = model_color("jsbsim"), model_color("reduced")
    fig, axs = subplots(4, 2, figsize=(13, 14))
    for ax, (name, column, label, unit) in zip(axs.flat, rows, strict=False):
        r = responses[name]
        flown_column = (r.bank, r.gamma, r.airspeed, r.course - r.course[0])[column]
        conv = unit or (lambda x: x)
        if column < 3:  # the turn's reference is a bank, not a course
            ref = r.reference[:, (1, 0, 2)[column]]
            ax.step(r.t, conv(ref), where="post", color="k", lw=0.8, label="reference")
        ax.plot(r.t, conv(flown_column), lw=1.6, color=jsbsim, label=f"JSBSim {aircraft}")
        ax.plot(r.t, conv(model[name][:, column]), "--", lw=1.4, color=reduced,
                label="reduced model")  # fmt: skip
        key = ("bank_deg", "gamma_deg", "airspeed_mps", "course_deg")[column]
        ax.set_title(f"{name.replace('_', ' ')}: residual RMS {residuals[name][key]:.3g}",
                     fontsize=10)  # fmt: skip
        ax.set_ylabel(label)
    climb = responses["climb"]
    ax = axs[2, 1]
    ax.plot(climb.t, np.degrees(climb.gamma), lw=1.6, color=jsbsim, label="JSBSim gamma [deg]")
    ax.plot(climb.t, np.degrees(model["climb"][:, 1]), "--", color=reduced,
            label="model gamma [deg]")  # fmt: skip
    ax.plot(climb.t, climb.airspeed - climb.airspeed[0], lw=1.6, color=jsbsim, alpha=0.55,
            label="JSBSim airspeed change [m/s]")  # fmt: skip
    ax.plot(climb.t, model["climb"][:, 2] - climb.airspeed[0], ":", color=reduced,
            label="model airspeed change [m/s]")  # fmt: skip
    res = residuals["climb"]
    ax.set_title(
        f"climb beyond the envelope: residual RMS "
        f"{res['gamma_deg']:.3g} deg, {res['airspeed_mps']:.3g} m/s",
        fontsize=10,
    )
    _polar(axs[3, 0], flown.trims, energy, residuals["trims"], jsbsim, reduced)
    axs[3, 1].set_axis_off()
    for ax in axs.flat[:6]:
        ax.set_xlabel("t [s]")
    for ax in axs.flat[:7]:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(f"reduced model of the {aircraft} identified from JSBSim")
    fig.tight_layout()
    return fig


def _polar(ax, trims, energy, residuals: dict, jsbsim: str, reduced: str) -> None:
    """C_D against C_L^2 over the trims, and the fitted polar."""
    q, area = trims.column("dynamic_pressure_pa"), trims.column("wing_area_m2")
    cl2 = (trims.column("lift_n") / (q * area)) ** 2
    ax.plot(cl2, trims.column("drag_n") / (q * area), "o", color=jsbsim, ms=4,
            label=f"JSBSim trims ({len(cl2)})")  # fmt: skip
    line = np.linspace(0.0, float(cl2.max()), 20)
    ax.plot(line, energy.cd0 + energy.k_induced * line, "--", color=reduced,
            label=f"C_D0 {energy.cd0:.4f} + k {energy.k_induced:.4f} C_L^2")  # fmt: skip
    ax.set_xlabel("C_L^2")
    ax.set_ylabel("C_D")
    ax.set_title(
        f"drag polar: residual RMS C_D {residuals['cd']:.2g}; thrust map "
        f"{residuals['thrust_n']:.3g} N",
        fontsize=10,
    )


def ladder_figures(
    results: list, ladder: list[dict], out_dir: str | Path, style: Style = DEFAULT_STYLE
) -> list[Path]:
    """``ladder.png`` and ``ladder_waterfall.png`` of a ladder run."""
    out = Path(out_dir)
    ends = [ending(r, style) for r in results]
    results = [prepared(r, style, required=False) for r in results]
    aircraft = results[-1].profile.name
    title = f"{results[0].scenario.name}: the ladder on the {aircraft}"
    return [
        save(ladder_paths(results, title, ends), out / "ladder.png", style),
        save(ladder_waterfall(ladder, aircraft), out / "ladder_waterfall.png", style),
    ]
