"""What every figure module shares: one colour per model, the paper's three trajectory views
(Figs. 3-5) with a collision marked where the path ends on a surface, body axes along a
path, the time window of the time axes, and writing a figure.

NED positions are drawn as North, East, altitude (= -z).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from matplotlib.figure import Figure
from matplotlib.layout_engine import PlaceHolderLayoutEngine
from matplotlib.patches import Circle

import nav
from dnfsim import interrupt
from dnfsim.plots.data import (
    DEFAULT_STYLE,
    Ending,
    Style,
    release_memory,
)

# the three trajectory views standing for the paper's Figs. 3-5
VIEW_NAMES = ("Fig. 3: perspective", "Fig. 4: top view (North up)", "Fig. 5: side view")

MODEL_COLORS = {
    "kinematic": "tab:blue",
    "kinematic-drift": "tab:cyan",
    "envelope": "tab:green",
    "reduced": "tab:purple",
    "jsbsim": "tab:orange",
}
"""The one colour of each model kind in every figure (the run's figures, the ladder's, the
batch report's); the same hues as the vehicles in Foxglove (:mod:`dnfsim.log.channels`)."""
OTHER_MODEL_COLOR = "tab:gray"  # a label that names no model kind (a user's own)
SERIES_COLORS = ("tab:brown", "tab:pink", "tab:olive", "darkgoldenrod", "black", "tab:gray")
"""The colour cycle of series that are no model (rates, errors, clearances, surfaces,
statuses): none of :data:`MODEL_COLORS`, so a colour always means the same model."""


def model_kind(model: str) -> str | None:
    """The kind of a model name or label: ``kinematic``, ``kinematic-drift`` (also spelled
    ``kinematic_drift``, its summary section, or ``drifting kinematic twin ...``),
    ``envelope``, ``reduced`` or ``jsbsim`` (``KIND:AIRCRAFT``, ``KIND:AIRCRAFT (...)``,
    ``kinematic twin of KIND:AIRCRAFT`` is the twin); ``None`` for anything else."""
    name = model.strip().replace("_", "-")
    if name.startswith(("kinematic-drift", "drifting kinematic")):
        return "kinematic-drift"
    if name.startswith("kinematic"):
        return "kinematic"
    kind = name.partition(":")[0]
    return kind if kind in MODEL_COLORS else None


def model_color(model: str) -> str:
    """The colour of ``model`` (a model name or label, :func:`model_kind`) in every figure."""
    kind = model_kind(model)
    return OTHER_MODEL_COLOR if kind is None else MODEL_COLORS[kind]


class Track(NamedTuple):
    """One path of a trajectory figure: ``label`` (its model: the colour,
    :func:`model_color`), ``p_ned`` (N, 3) units, ``axis`` (N, 3) the body axis drawn as
    short arrows, or None, and ``end``: where it ended on a surface (:func:`ending`)."""

    label: str
    p_ned: np.ndarray
    axis: np.ndarray | None = None
    end: Ending | None = None


def mark_end(ax, xy: Sequence[float], what: str, color: str) -> None:
    """A collision point: a large cross in the model's colour, edged in red."""
    ax.plot(*xy, marker="X", ms=13, color=color, mec="tab:red", mew=1.8, ls="none",
            label=what, zorder=5)  # fmt: skip


def rates_legend(ax) -> None:
    """The legend of a rates history (Fig. 6), outside the axes on the right: rates fill
    the whole plot, wherever a legend inside would sit it would cover some."""
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, fontsize=9)


def time_window(fig: Figure, style: Style) -> Figure:
    """Limit every time axis (x label ``t [s]``, and the axes sharing it) of ``fig`` to the
    style's ``--t0 .. --t1``: a twin that ended before the window (one sample kept) does not
    stretch the axes back to its end."""
    if style.t0 is None and style.t1 is None:
        return fig
    for ax in fig.axes:
        if ax.get_xlabel().startswith("t [s]"):
            lo, hi = ax.get_xlim()
            ax.set_xlim(lo if style.t0 is None else style.t0, hi if style.t1 is None else style.t1)
    return fig


def _sphere(ax, center_ned, radius, color, alpha):
    u, v = np.mgrid[0 : 2 * np.pi : 24j, 0 : np.pi : 12j]
    x = center_ned[0] + radius * np.cos(u) * np.sin(v)
    y = center_ned[1] + radius * np.sin(u) * np.sin(v)
    z = -center_ned[2] + radius * np.cos(v)
    ax.plot_surface(x, y, z, color=color, alpha=alpha, linewidth=0, shade=True)


def trajectory_views(
    workspace: nav.Workspace,
    target_ned: Sequence[float],
    paths: Sequence[Track],
    title: str,
) -> Figure:
    """Three 3-D views of paths among the obstacles, each in its model's colour
    (:func:`model_color`); a path that ended on a surface ends in a cross (:func:`mark_end`).
    """
    fig = Figure(figsize=(17, 5.6))
    ax3 = fig.add_subplot(1, 3, 1, projection="3d")
    for ob in workspace.obstacles:
        _sphere(ax3, ob.center_ned, ob.radius, "tab:red", 0.35)
    pts = np.vstack([t.p_ned for t in paths] + [workspace.centers_ned, [target_ned]])
    span = max(float(np.ptp(pts, axis=0).max()), 1.0)
    for label, p, axis, end in paths:
        color = model_color(label)
        ax3.plot(p[:, 0], p[:, 1], -p[:, 2], color=color, lw=1.6, label=label)
        ax3.scatter([p[0, 0]], [p[0, 1]], [-p[0, 2]], color=color, marker="o")
        if axis is not None and len(p) > 1:
            idx = np.linspace(0, len(p) - 1, 25).astype(int)
            ax3.quiver(p[idx, 0], p[idx, 1], -p[idx, 2], axis[idx, 0], axis[idx, 1],
                       -axis[idx, 2], length=0.05 * span, color=color, lw=0.8)  # fmt: skip
        if end is not None:
            e = end.p_ned
            mark_end(ax3, ([e[0]], [e[1]], [-e[2]]), f"{label}: {end.what}", color)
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
        for label, p, axis, end in paths:
            color = model_color(label)
            ax.plot(sh * p[:, ch], sv * p[:, cv], color=color, lw=1.6, label=label)
            ax.plot(sh * p[0, ch], sv * p[0, cv], "o", color=color)
            if axis is not None and len(p) > 1:
                idx = np.linspace(0, len(p) - 1, 25).astype(int)
                ax.quiver(sh * p[idx, ch], sv * p[idx, cv], sh * axis[idx, ch],
                          sv * axis[idx, cv], color=color, width=0.003, scale=30)  # fmt: skip
            if end is not None:
                mark_end(ax, (sh * end.p_ned[ch], sv * end.p_ned[cv]), end.what, color)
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
    figure's memory goes with it), cycling through :data:`SERIES_COLORS`."""
    fig = Figure(figsize=figsize)
    axes = fig.subplots(*args, **kwargs)
    series_colors(fig)
    return fig, axes


def series_colors(fig: Figure) -> Figure:
    """Every axes of ``fig`` cycling through :data:`SERIES_COLORS` (a series drawn without
    a colour never takes a model's)."""
    for ax in fig.axes:
        ax.set_prop_cycle(color=SERIES_COLORS)
    return fig


def save(fig: Figure, path: Path, style: Style = DEFAULT_STYLE) -> Path:
    """Write a figure (the style's format and resolution; its time axes limited to the
    style's window, :func:`time_window`) and release its memory (the renderer's buffers
    wait for the garbage collector otherwise: a long run's figures would pile up)."""
    path = path.with_suffix(f".{style.fmt}")
    time_window(fig, style)
    if isinstance(fig.get_layout_engine(), PlaceHolderLayoutEngine):
        # what tight_layout() leaves behind: savefig would lay the figure out again, an
        # extra pass over every artist with nothing to place (0.2-0.35 s of a run's eight
        # figures, benchmarks/bench_figures.py; the pixels are the same)
        fig.set_layout_engine(None)
    fig.savefig(path, dpi=style.dpi)
    fig.clear()
    release_memory()
    interrupt.checkpoint()  # a Ctrl-C held while the figure was drawn (dnfsim.interrupt)
    return path
