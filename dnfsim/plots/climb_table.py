"""The figures of ``dnfsim climb-table``: the measured climb table (sustained climb and
descent against calibrated airspeed, one panel per altitude, one line per bank) and the
inner loops' checks flown with it (step responses, the climbing turn)."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from dnfsim.plots.common import save
from fdm_bridge.autopilot.checks import Response
from fdm_bridge.climb_table import ClimbTable

MAX_PANELS = 6


def climb_table_figure(table: ClimbTable, title: str, path: Path) -> Path:
    """Draw ``table`` into ``path`` (PNG): up to :data:`MAX_PANELS` altitudes of the grid
    (evenly picked, the lowest and highest included); points JSBSim could not fly are
    marked with crosses (their values are copied from a neighbour)."""
    n_alt = len(table.altitude_m)
    picks = sorted(set(np.linspace(0, n_alt - 1, min(n_alt, MAX_PANELS)).round().astype(int)))
    cols = min(3, len(picks))
    rows = math.ceil(len(picks) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 3.8 * rows), squeeze=False)
    speeds = np.array(table.calibrated_airspeed_mps)
    climb = np.degrees(np.array(table.max_climb_rad))
    descent = np.degrees(np.array(table.max_descent_rad))
    unheld = set(table.untrimmed)
    for ax, a in zip(axes.flat, picks, strict=False):
        for b, bank in enumerate(table.bank_rad):
            color = f"C{b}"
            label = f"bank {math.degrees(bank):.0f} deg"
            ax.plot(speeds, climb[a, :, b], "-o", color=color, ms=3, label=label)
            ax.plot(speeds, -descent[a, :, b], "--", color=color, lw=1)
            bad = [s for s in range(len(speeds)) if (a, s, b) in unheld]
            if bad:
                ax.plot(speeds[bad], climb[a, bad, b], "x", color="k", ms=7)
                ax.plot(speeds[bad], -descent[a, bad, b], "x", color="k", ms=7)
        ax.axhline(0.0, color="0.6", lw=0.8)
        ax.set_title(f"{table.altitude_m[a]:g} m MSL")
        ax.set_xlabel("calibrated airspeed [m/s]")
        ax.set_ylabel("sustained gamma [deg]")
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(picks) :]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=8, loc="lower left")
    fig.suptitle(
        f"{title}: steepest sustained climb (solid, throttle {table.max_throttle:g}) and "
        "descent (dashed, idle); x: not flyable, copied"
    )
    fig.tight_layout()
    return save(fig, path)


_STEP_LABELS = {
    "bank": ("bank", "deg"),
    "gamma": ("flight-path angle", "deg"),
    "airspeed": ("true airspeed", "m/s"),
    "reversal": ("bank (reversal)", "deg"),
}


def step_responses_figure(responses: list[Response], title: str, path: Path) -> Path:
    """Step responses (:func:`fdm_bridge.autopilot.checks.step_response`): one row per
    kind, one column per airspeed, one line per autopilot; the commanded step dashed."""
    kinds = list(dict.fromkeys(r.kind for r in responses))
    speeds = sorted({r.calibrated_airspeed_mps for r in responses})
    fig, axes = plt.subplots(len(kinds), len(speeds), figsize=(6.0 * len(speeds), 2.8 * len(kinds)),
                             squeeze=False)  # fmt: skip
    autopilots = list(dict.fromkeys(r.autopilot for r in responses))
    for r in responses:
        ax = axes[kinds.index(r.kind), speeds.index(r.calibrated_airspeed_mps)]
        name, unit = _STEP_LABELS[r.kind]
        scale = 1.0 if unit == "m/s" else 180.0 / math.pi
        color = f"C{autopilots.index(r.autopilot)}"
        label = (
            f"{r.autopilot}: rise {r.rise_s:.1f} s, overshoot {r.overshoot_pct:.0f} %"
            if r.kind != "reversal"
            else f"{r.autopilot}: max |beta| {math.degrees(r.max_beta_rad):.1f} deg"
        )
        ax.plot(r.t_s, r.value * scale, color=color, label=label)
        if r.kind == "reversal":
            ax.plot(r.t_s, np.degrees(r.beta_rad) * 5.0, color=color, lw=0.8, ls=":")
        ax.plot(r.t_s, r.reference * scale if r.kind != "airspeed" else r.reference, "k--", lw=0.8)
        ax.set_title(f"{name} at {r.calibrated_airspeed_mps:.1f} m/s CAS", fontsize=10)
        ax.set_ylabel(f"{name} [{unit}]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="lower right")
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle(f"{title}: step responses (dashed: the reference; dotted: 5 x sideslip)")
    fig.tight_layout()
    return save(fig, path)


def climbing_turn_figure(responses: list[Response], title: str, path: Path) -> Path:
    """The climbing turn (:func:`fdm_bridge.autopilot.checks.climbing_turn`) of each
    autopilot: calibrated airspeed, flight-path angle, alpha, throttle."""
    fig, axes = plt.subplots(4, 1, figsize=(9.0, 9.0), sharex=True)
    for i, r in enumerate(responses):
        color = f"C{i}"
        end = f", stall at {r.stalled_at_s:.0f} s" if r.stalled_at_s is not None else ""
        axes[0].plot(r.t_s, r.calibrated_mps, color=color, label=f"{r.autopilot}{end}")
        axes[1].plot(r.t_s, np.degrees(r.gamma_rad), color=color)
        axes[2].plot(r.t_s, np.degrees(r.alpha_rad), color=color)
        axes[3].plot(r.t_s, r.throttle, color=color)
    for ax, label in zip(
        axes, ("CAS [m/s]", "gamma [deg]", "alpha [deg]", "throttle"), strict=True
    ):
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(title)
    fig.tight_layout()
    return save(fig, path)
