"""The batch report's figures (matplotlib, no pyplot state): outcome rates against a swept
parameter, distributions, paired scatter plots, the ladder's increments and galleries of
the worst cases drawn from each run's ``track.json`` (so they exist under ``--no-logs``).

Top views show each obstacle honestly for a path that passes above or below it: its full
extent seen from above as a dashed outline, and filled, its cross-section at the altitude
of the drawn path where the path passes closest to it (nothing filled when the path passes
wholly above or below). They are zoomed on the paths, the start and the target; a run that
ended on a surface ends in a cross.

Every model is drawn in its one colour (:func:`dnfsim.plots.common.model_color`), as in
the run's own figures; each status has its own colour, none of a model's
(:data:`STATUS_COLORS`). A law card's worst case (:func:`case_figure`) is a top view beside
the altitude along the path.
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

import nav
from dnfsim.batch import labels
from dnfsim.batch.stats import wilson
from dnfsim.plots.common import mark_end, model_color, model_kind
from dnfsim.plots.data import COLLISION_STATUSES

DPI = 90
Row = dict[str, Any]
LOG_SPAN = 100.0
"""A paired panel whose values (all > 0) span more than this factor is drawn on log axes."""
HATCHES = ("", "//", "..", "xx")  # a second, third ... model of the same kind
STATUS_COLORS = {
    "arrived": "black",
    "captured": "darkgoldenrod",
    "collision": "tab:red",
    "ground": "tab:brown",
    "stall": "tab:pink",
    "upset": "tab:olive",
    "diverged": "slategray",
    "timeout": "tab:gray",
    "error": "magenta",
}
"""One colour per status in every figure of the report (none of a model's)."""


def status_color(status: str) -> str:
    """The colour of ``status`` (:data:`STATUS_COLORS`; another status: dark grey)."""
    return STATUS_COLORS.get(status, "0.2")


def _wrapped(text: str, width: int) -> str:
    """``text`` broken into lines of at most ``width`` characters (an axis label that
    would otherwise run past its panel)."""
    return "\n".join(textwrap.wrap(text, width)) or text


def save(figure: Figure, path: Path) -> Path:
    """Write ``figure`` as PNG (the folder is created)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=DPI)
    return path


def outcome_rates(
    panels: dict[str, list[Row]], key: str, values: Sequence[Any], statuses: list[str]
) -> Figure:
    """Share of runs ending in each status against one swept parameter, one panel per model
    (``panels``: model -> its rows), with 95 % Wilson intervals."""
    fig = Figure(figsize=(2.5 + 3.2 * len(panels), 3.6), layout="constrained")
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    x = np.arange(len(values))
    names = [labels.value(key, v) for v in values]
    for ax, (model, rows) in zip(axes, panels.items(), strict=True):
        width = 0.6 / max(1, len(statuses))
        for j, status in enumerate(statuses):
            k = np.array(
                [sum(r["status"] == status for r in rows if r.get(key) == v) for v in values]
            )
            n = np.array([sum(r.get(key) == v for r in rows) for v in values])
            if not k.any():
                continue
            rate = np.where(n > 0, k / np.maximum(n, 1), np.nan)
            lo, hi = np.array([wilson(int(a), int(b)) for a, b in zip(k, n, strict=True)]).T
            offset = (j - (len(statuses) - 1) / 2) * width
            ax.errorbar(
                x + offset,
                rate,
                yerr=[rate - lo, hi - rate],
                fmt="o-",
                ms=4,
                capsize=2,
                lw=1,
                color=status_color(status),
                label=status,
            )
        ax.set_xticks(
            x,
            names,
            rotation=30 if len(values) > 4 else 0,
            ha="right" if len(values) > 4 else "center",
        )
        ax.set(
            title=model,
            xlabel=labels.parameter(key),
            ylim=(-0.03, 1.03),
            ylabel="share of runs (95 % Wilson interval)",
        )
        ax.grid(alpha=0.3)
    axes[-1].legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.0, 1.0))
    return fig


def distributions(
    panels: list[tuple[str, Callable[[Row], Any]]], by_model: dict[str, list[Row]]
) -> Figure | None:
    """Histograms per model of each ``(label with unit, value of a row)`` panel, each model
    in its colour (two aircraft of one kind told apart by hatching)."""
    fig = Figure(figsize=(3.8 * len(panels), 3.5), layout="constrained")
    kinds = [model_kind(m) or m for m in by_model]
    hatch = {m: HATCHES[kinds[:i].count(kinds[i]) % len(HATCHES)] for i, m in enumerate(by_model)}
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    drawn = False
    for ax, (label, get) in zip(axes, panels, strict=True):
        data = {m: _finite([get(r) for r in rows]) for m, rows in by_model.items()}
        everything = np.concatenate([d for d in data.values()] or [np.zeros(0)])
        if everything.size == 0:
            ax.text(0.5, 0.5, "no data", ha="center", transform=ax.transAxes)
            ax.set(xlabel=_wrapped(label, 40))
            continue
        bins = np.histogram_bin_edges(everything, bins=min(30, max(5, everything.size // 3)))
        for model, values in data.items():
            if values.size:
                ax.hist(values, bins=bins, alpha=0.55, color=model_color(model),
                        hatch=hatch[model], label=f"{model} ({values.size})")  # fmt: skip
                drawn = True
        ax.set(xlabel=_wrapped(label, 40), ylabel="runs")
        ax.legend(fontsize="small")
    return fig if drawn else None


def paired_scatter(
    title: str,
    names: tuple[str, str],
    panels: list[tuple[str, list[tuple[Any, Any, str]]]],
) -> Figure | None:
    """Scatter plots of the same case under two models: each panel ``(label with unit,
    [(value of the first, value of the second, status of the second)])``.

    Both axes of a panel share one range, so the y = x line is its diagonal; values that
    are all > 0 and span more than :data:`LOG_SPAN` (a kinematic miss of 0.001 unit beside
    a flown one of 100) are drawn on log axes."""
    if not any(points for _, points in panels):
        return None
    fig = Figure(figsize=(4.6 * len(panels), 4.6), layout="constrained")
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    for ax, (label, points) in zip(axes, panels, strict=True):
        every = []
        for status in sorted({p[2] for p in points}):
            pairs = [(a, b) for a, b, s in points if s == status and None not in (a, b)]
            xy = np.array(pairs, dtype=float).reshape(-1, 2)
            if len(xy):
                ax.scatter(xy[:, 0], xy[:, 1], s=14, color=status_color(status), label=status)
                every.append(xy)
        if every:
            _diagonal(ax, np.concatenate(every).ravel())
            ax.legend(fontsize="small", title=f"{names[1]} status", title_fontsize="small")
        ax.set_xlabel(_wrapped(f"{names[0]}: {label}", 46), fontsize="small")
        ax.set_ylabel(_wrapped(f"{names[1]}: {label}", 46), fontsize="small")
        ax.grid(alpha=0.3)
    fig.suptitle(title, fontsize="medium")
    return fig


def _diagonal(ax: Any, values: np.ndarray) -> None:
    """One range for both axes of ``ax`` (log when the values ask for it) and the y = x line
    across it."""
    values = values[np.isfinite(values)]
    lo, hi = float(values.min()), float(values.max())
    if lo > 0 and hi / lo > LOG_SPAN:
        ax.set(xscale="log", yscale="log")
        lo, hi = lo / 2, hi * 2
    else:
        pad = 0.05 * (hi - lo) or max(abs(hi), 1.0) * 0.05
        lo, hi = lo - pad, hi + pad
    ax.set(xlim=(lo, hi), ylim=(lo, hi), aspect="equal")
    ax.plot([lo, hi], [lo, hi], color="grey", lw=0.8, label="y = x")


def arrival_rates(board: dict[str, Any]) -> Figure | None:
    """A suite's ``arrived`` rate per law, pooled over the families, with its 95 % Wilson
    interval as ``scoreboard.json`` holds it (its ``pooled`` cells): one panel per
    aircraft, one colour per rung (:func:`model_color`)."""
    pooled = {(c["law"], c["aircraft"], c["rung"]): c for c in board["pooled"]}
    aircraft = [a for a in board["aircraft"] if any(k[1] == a for k in pooled)]
    if not aircraft:
        return None
    laws = board["laws"]
    panel_in = max(2.4, 0.75 * len(laws))  # a panel holds its tick labels with one law too
    fig = Figure(figsize=(1.2 + panel_in * len(aircraft), 4.0), layout="constrained")
    axes = fig.subplots(1, len(aircraft), squeeze=False, sharey=True)[0]
    x = np.arange(len(laws))
    width = 0.5 / max(1, len(board["rungs"]))
    for ax, ac in zip(axes, aircraft, strict=True):
        for j, rung in enumerate(board["rungs"]):
            cells = [pooled.get((law, ac, rung)) for law in laws]
            arrived = [c["statuses"]["arrived"] if c else None for c in cells]
            rate = np.array([np.nan if a is None else a["rate"] for a in arrived], dtype=float)
            lo = np.array([np.nan if a is None else a["low"] for a in arrived], dtype=float)
            hi = np.array([np.nan if a is None else a["high"] for a in arrived], dtype=float)
            runs = max((c["runs"] for c in cells if c), default=0)
            ax.errorbar(x + (j - (len(board["rungs"]) - 1) / 2) * width, rate,
                        yerr=[rate - lo, hi - rate], fmt="o", ms=5, capsize=3,
                        color=model_color(rung), label=f"{rung} ({runs} runs a law)")  # fmt: skip
        ax.set_xticks(x, [labels.law(law) for law in laws], rotation=35, ha="right")
        ax.set(title=ac, ylim=(-0.03, 1.03))
        ax.grid(alpha=0.3, axis="y")
    axes[0].set_ylabel("arrived, pooled (95 % Wilson)")
    handles, names = axes[0].get_legend_handles_labels()  # one legend for every panel
    fig.legend(handles, names, loc="outside lower center", ncols=len(board["rungs"]),
               fontsize="small")  # fmt: skip
    return fig


def increments(rungs: list[str], values: list[np.ndarray], unit: str) -> Figure | None:
    """Box plots of the cross-track deviation each rung of a ladder adds."""
    if not any(v.size for v in values):
        return None
    fig = Figure(figsize=(1.8 + 1.6 * len(rungs), 3.6), layout="constrained")
    ax = fig.subplots()
    boxes = ax.boxplot(
        [v if v.size else [np.nan] for v in values], tick_labels=rungs, patch_artist=True
    )
    for box, rung in zip(boxes["boxes"], rungs, strict=True):
        box.set(facecolor=model_color(rung), alpha=0.6)
    ax.axhline(0, color="grey", lw=0.8)
    ax.set(ylabel=f"cross-track RMS added by the rung ({unit})", xlabel="rung (batch order)")
    ax.grid(alpha=0.3)
    return fig


def gallery(
    items: list[tuple[str, nav.Scenario, dict[str, list], str | None, str]],
) -> Figure | None:
    """Top views of cases: ``(title, scenario, track.json contents, flown model or None,
    status of the drawn model)``."""
    if not items:
        return None
    cols = min(3, len(items))
    n_rows = math.ceil(len(items) / cols)
    fig = Figure(figsize=(4.2 * cols, 4.3 * n_rows), layout="constrained")
    axes = fig.subplots(n_rows, cols, squeeze=False)
    for ax in axes.flat[len(items) :]:
        ax.set_axis_off()
    for ax, (title, scenario, tracks, flown, status) in zip(axes.flat, items, strict=False):
        top_view(ax, scenario, tracks, flown, status)
        ax.set_title(title, fontsize="small")
    handles, names = axes.flat[0].get_legend_handles_labels()
    if handles:
        fig.legend(handles, names, loc="outside lower center", ncols=len(names), fontsize="small")
    return fig


def top_view(
    ax: Any,
    scenario: nav.Scenario,
    tracks: dict[str, list],
    flown: str | None,
    status: str | None = None,
) -> None:
    """East-north view of one case: the paths of ``tracks`` (units; each in its model's
    colour, the twins dashed), the world and the obstacles (outline: full extent; filled:
    the cross-section at the drawn path's altitude where it passes closest); the drawn
    model's path ends in a cross when its ``status`` ended it on a surface."""
    from matplotlib.patches import Circle

    ws = scenario.workspace
    paths = {name: np.asarray(p, dtype=float).reshape(-1, 3) for name, p in tracks.items()}
    main = paths.get(flown) if flown else paths.get("kinematic")
    ax.add_patch(Circle((0, 0), ws.radius, fill=False, color="k", lw=0.8))
    for ob in ws.obstacles:
        c = np.asarray(ob.center_ned)
        ax.add_patch(Circle((c[1], c[0]), ob.radius, fill=False, ls="--", lw=0.7, color="tab:grey"))
        if main is not None and len(main):
            nearest = main[np.argmin(np.linalg.norm(main - c, axis=1))]
            dz = nearest[2] - c[2]
            if abs(dz) < ob.radius:
                ax.add_patch(
                    Circle(
                        (c[1], c[0]),
                        math.sqrt(ob.radius**2 - dz**2),
                        color="tab:grey",
                        alpha=0.55,
                        lw=0,
                    )
                )
    twin = {"kinematic": "--", "kinematic-drift": ":"}
    for name, p in paths.items():
        if len(p):
            ls = twin.get(name, "-") if flown else "-"
            lw = 1.0 if ls != "-" else 1.3
            ax.plot(p[:, 1], p[:, 0], label=name, color=model_color(name), ls=ls, lw=lw)
    if status in COLLISION_STATUSES and main is not None and len(main):
        name = flown or "kinematic"
        mark_end(ax, (main[-1, 1], main[-1, 0]), status, model_color(name))
    ax.plot(scenario.start_ned[1], scenario.start_ned[0], "o", color="tab:green", ms=4)
    ty, tx = scenario.target_ned[1], scenario.target_ned[0]
    ax.plot(ty, tx, "*", color="tab:red", ms=9)
    arrow = 0.12 * ws.radius
    ax.annotate(
        "",
        xy=(
            ty + arrow * math.sin(scenario.target_azimuth),
            tx + arrow * math.cos(scenario.target_azimuth),
        ),
        xytext=(ty, tx),
        arrowprops=dict(arrowstyle="->", color="tab:red"),
    )
    # a square view of what happened (the paths, start and target), not of the whole world
    points = np.vstack([p[:, :2] for p in paths.values() if len(p)]
                       + [[scenario.start_ned[:2], scenario.target_ned[:2]]])  # fmt: skip
    centre = (points.min(axis=0) + points.max(axis=0)) / 2
    half = min(ws.radius, max(0.6 * np.ptp(points, axis=0).max(), 0.15 * ws.radius))
    ax.set(
        xlabel="east (units)",
        ylabel="north (units)",
        aspect="equal",
        xlim=(centre[1] - half, centre[1] + half),
        ylim=(centre[0] - half, centre[0] + half),
    )


def case_figure(
    title: str, scenario: nav.Scenario, tracks: dict[str, list], flown: str, status: str
) -> Figure:
    """One case of a law card: the top view (:func:`top_view`) beside the altitude along
    the path (:func:`altitude_view`)."""
    fig = Figure(figsize=(9.6, 4.2), layout="constrained")
    top, side = fig.subplots(1, 2, width_ratios=(1, 1.25))
    top_view(top, scenario, tracks, flown, status)
    altitude_view(side, scenario, tracks, flown, status)
    handles, names = top.get_legend_handles_labels()
    fig.legend(handles, names, loc="outside lower center", ncols=len(names), fontsize="small")
    fig.suptitle(title, fontsize="medium")
    return fig


def altitude_view(
    ax: Any, scenario: nav.Scenario, tracks: dict[str, list], flown: str, status: str
) -> None:
    """Altitude (units, -z) against the distance along each path of ``tracks``; the flown
    path solid, its twins dashed. Each obstacle the flown path passes over, under, through
    or within a vehicle radius of is drawn at the point of the path nearest to it: dashed,
    its full vertical extent; filled, the altitudes it fills there (a sphere's chord at that
    point's horizontal distance from its centre, when inside it). Nothing is drawn of an
    obstacle the path passes beside. The start is a green dot, the target's altitude a red
    dotted line."""
    paths = {name: np.asarray(p, dtype=float).reshape(-1, 3) for name, p in tracks.items()}
    along = {n: np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))]
             for n, p in paths.items() if len(p)}  # fmt: skip
    main = paths.get(flown)
    if main is not None and len(main):
        for ob in scenario.workspace.obstacles:
            c = np.asarray(ob.center_ned)
            i = int(np.argmin(np.linalg.norm(main - c, axis=1)))
            horizontal = float(np.linalg.norm(main[i, :2] - c[:2]))
            if horizontal >= ob.radius + scenario.workspace.vehicle_radius:
                continue
            s = along[flown][i]
            ax.plot([s, s], [-c[2] - ob.radius, -c[2] + ob.radius], color="tab:grey", lw=0.8,
                    ls="--")  # fmt: skip
            if horizontal < ob.radius:
                half = math.sqrt(ob.radius**2 - horizontal**2)
                ax.plot([s, s], [-c[2] - half, -c[2] + half], color="tab:grey", lw=5,
                        alpha=0.55, solid_capstyle="butt")  # fmt: skip
    for name, p in paths.items():
        if len(p):
            ls = {"kinematic": "--", "kinematic-drift": ":"}.get(name, "-")
            ax.plot(along[name], -p[:, 2], color=model_color(name), ls=ls,
                    lw=1.3 if ls == "-" else 1.0, label=name)  # fmt: skip
    if status in COLLISION_STATUSES and main is not None and len(main):
        mark_end(ax, (along[flown][-1], -main[-1, 2]), status, model_color(flown))
    ax.plot(0.0, -scenario.start_ned[2], "o", color="tab:green", ms=4)
    ax.axhline(-scenario.target_ned[2], color="tab:red", ls=":", lw=1.0)
    ax.set(xlabel="distance along the path (units)", ylabel="altitude (units)")
    ax.grid(alpha=0.3)


def _finite(values: list[Any]) -> np.ndarray:
    arr = np.array(
        [v for v in values if isinstance(v, int | float) and not isinstance(v, bool)], dtype=float
    )
    return arr[np.isfinite(arr)]
