"""The figure of a measured climb table (``dnfsim envelope``): sustained climb and descent
against calibrated airspeed, one panel per altitude, one line per bank."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from dnfsim.plots.common import save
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
