"""What every figure module shares: the paper's three trajectory views (Figs. 3-5), body
axes along a path, and writing a figure.

NED positions are drawn as North, East, altitude (= -z).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle

import nav
from dnfsim.plots.data import DEFAULT_STYLE, Style, release_memory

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
) -> Figure:
    """Three 3-D views of paths among the obstacles.

    Parameters
    ----------
    paths : ``(label, p_ned (N, 3) units, axis_ned (N, 3) or None)``; the body axis is drawn
        as short arrows along the path when given.
    """
    fig = Figure(figsize=(17, 5.6))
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
            ax.add_patch(Circle((sh * c[ch], sv * c[cv]), ob.radius, color="tab:red",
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


def body_axes(state: np.ndarray) -> np.ndarray:
    """(N, 3) body l_1 axes (J_I of eq. 2) from (N, >=6) states."""
    return nav.body_axes(state[:, 4], state[:, 5])


def unwrapped(angle: np.ndarray, around: np.ndarray | None = None) -> np.ndarray:
    """Degrees without 360-degree jumps: ``angle`` unwrapped, or (with ``around``, itself
    unwrapped in rad) the branch of ``angle`` nearest to ``around`` at each sample."""
    if around is None:
        return np.degrees(np.unwrap(angle))
    return np.degrees(around + nav.result.wrap(angle - around))


def subplots(*args, figsize: tuple[float, float], **kwargs) -> tuple[Figure, Any]:
    """A figure and its axes (matplotlib's object interface: no pyplot state, so that a
    figure's memory goes with it)."""
    fig = Figure(figsize=figsize)
    return fig, fig.subplots(*args, **kwargs)


def save(fig: Figure, path: Path, style: Style = DEFAULT_STYLE) -> Path:
    """Write a figure (the style's format and resolution) and release its memory (the
    renderer's buffers wait for the garbage collector otherwise: a long run's figures
    would pile up)."""
    path = path.with_suffix(f".{style.fmt}")
    fig.savefig(path, dpi=style.dpi)
    fig.clear()
    release_memory()
    return path
