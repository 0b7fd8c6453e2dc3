"""The figures themselves: one colour per model in every figure module (the run's, the
ladder's, the batch report's), a collision marked on the trajectory figures, the time window
of ``dnfsim plot --t0 --t1`` on every time axis, legends and labels that cover no data and
are not cut (measured on the drawn figure), log axes for paired values that span decades."""

from __future__ import annotations

import dataclasses
import gc
import weakref
from unittest import mock

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure

import nav
from dnfsim.batch import figures as bf
from dnfsim.models.envelope import fly_envelope
from dnfsim.plots import common, flight, kinematic, ladder
from dnfsim.plots.common import MODEL_COLORS, Track, model_color, model_kind
from dnfsim.plots.data import (
    Ending,
    FlightFigureData,
    Style,
    ending,
    frozen_heap,
    prepared,
    release_memory,
)
from fdm_bridge import load_profile
from fdm_bridge.setup import Setup
from nav.law import make_law
from tests.conftest import SCENARIOS

pytestmark = pytest.mark.jsbsim  # flies JSBSim (`make test-fast` leaves it out)


@pytest.fixture(scope="module")
def runs():
    """The c172p approach: the kinematic twin and the envelope rung (a point mass: fast)."""
    s = nav.load_scenario(SCENARIOS / "c172p-approach.toml")
    setup = Setup.of(s, load_profile("c172p"))
    return nav.simulate(s), fly_envelope(setup, make_law("dnf", s, setup.vehicle))


def same(a, b) -> bool:
    return np.allclose(to_rgba(a), to_rgba(b))


def rendered(fig: Figure):
    """Draw ``fig`` (Agg, as saved) and return its renderer, for measuring extents."""
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return canvas.get_renderer()


def labelled_lines(fig: Figure) -> list:
    return [ln for ax in fig.axes for ln in ax.get_lines() if not ln.get_label().startswith("_")]


def test_one_colour_per_model_kind():
    assert len(set(MODEL_COLORS.values())) == len(MODEL_COLORS)
    names = {
        "kinematic": "kinematic",
        "kinematic twin of jsbsim:c172p": "kinematic",
        "kinematic-drift": "kinematic-drift",
        "kinematic_drift": "kinematic-drift",
        "drifting kinematic twin of jsbsim:c172p": "kinematic-drift",
        "envelope:c172p": "envelope",
        "reduced:J3Cub": "reduced",
        "jsbsim:c172p": "jsbsim",
        "jsbsim:aircraft/my_plane.toml": "jsbsim",
    }
    for name, kind in names.items():
        assert model_kind(name) == kind, name
        assert model_color(name) == MODEL_COLORS[kind]
    assert model_kind("pure-pursuit") is None and model_color("x") == common.OTHER_MODEL_COLOR


def test_run_figures_draw_each_model_in_its_colour(runs):
    kin, env = runs
    s = kin.scenario
    views = common.trajectory_views(
        s.workspace,
        s.target_ned,
        [Track(kin.model, kin.state[:, :3]), Track(env.model, env.p_units)],
        "t",
    )
    figs = [views, flight.comparison(kin, env), flight.flight_tracking(env)]
    figs.append(kinematic.kinematic_diagnostics(kin))
    checked = set()
    for fig in figs:
        for line in labelled_lines(fig):
            label = line.get_label().removeprefix("flown (").split(":")[0]
            if label in ("kinematic", "envelope"):
                assert same(line.get_color(), MODEL_COLORS[label]), line.get_label()
                checked.add(label)
    assert checked == {"kinematic", "envelope"}
    # series that are no model (rates, surfaces, attitude errors) take no model's colour
    env_sliced = prepared(env, Style())
    others = [kinematic.kinematic_rates(kin), flight.flight_rates(env_sliced),
              flight.flight_surfaces(env_sliced)]  # fmt: skip
    diagnostics = kinematic.kinematic_diagnostics(kin)
    others_lines = [ln for fig in others for ln in fig.axes[0].get_lines()]
    others_lines += diagnostics.axes[2].get_lines()  # the attitude errors
    assert len(others_lines) >= 10
    for line in others_lines:
        assert not any(same(line.get_color(), c) for c in MODEL_COLORS.values()), line
    u = diagnostics.axes[1].get_lines()  # the speed u is the model's
    assert same(u[0].get_color(), MODEL_COLORS["kinematic"])


def test_ladder_and_batch_figures_use_the_same_colours(runs):
    kin, env = runs
    rows = [
        {"model": "kinematic", "status": "captured", "vs_jsbsim": {"cross_track_rms": 3.0}},
        {
            "model": "envelope:c172p",
            "status": "arrived",
            "vs_previous": {"cross_track_rms": 2.0},
            "vs_jsbsim": {"cross_track_rms": 1.0},
        },
        {
            "model": "jsbsim:c172p",
            "status": "arrived",
            "vs_previous": {"cross_track_rms": 1.0},
            "vs_jsbsim": {"cross_track_rms": 0.0},
        },
    ]
    fig = ladder.ladder_waterfall(rows, "c172p")
    for ax in fig.axes:
        for bar, row in zip(ax.patches, rows, strict=True):
            assert same(bar.get_facecolor(), model_color(row["model"]))
    assert fig.axes[0].patches[1].get_hatch() == "//"  # the outcome changes at the envelope
    by_model = {
        "kinematic": [{"v": 1.0}, {"v": 2.0}],
        "jsbsim:c172p": [{"v": 5.0}, {"v": 6.0}],
        "jsbsim:J3Cub": [{"v": 5.0}, {"v": 7.0}],
    }
    fig = bf.distributions([("v (units)", lambda r: r["v"])], by_model)
    ax = fig.axes[0]
    handles, names = ax.get_legend_handles_labels()
    hatches = []
    for handle, name in zip(handles, names, strict=True):
        patch = handle.patches[0] if hasattr(handle, "patches") else handle
        assert same(patch.get_facecolor()[:3], to_rgba(model_color(name.split(" (")[0]))[:3])
        hatches.append(patch.get_hatch() or "")
    assert len(set(hatches[1:])) == 2  # two aircraft of one kind: told apart
    ax = Figure().subplots()
    tracks = {"kinematic": kin.state[:, :3].tolist(), "envelope:c172p": env.p_units.tolist()}
    bf.top_view(ax, kin.scenario, tracks, "envelope:c172p", "collision")
    colors = {ln.get_label(): ln.get_color() for ln in ax.get_lines()}
    assert same(colors["kinematic"], MODEL_COLORS["kinematic"])
    assert same(colors["envelope:c172p"], MODEL_COLORS["envelope"])
    cross = [ln for ln in ax.get_lines() if ln.get_marker() == "X"]
    assert len(cross) == 1 and np.allclose(cross[0].get_xydata()[0], env.p_units[-1, [1, 0]])
    fig = bf.increments(["envelope:c172p", "jsbsim:c172p"], [np.ones(3), np.ones(3)], "units")
    boxes = [p for p in fig.axes[0].patches]
    assert same(boxes[0].get_facecolor()[:3], to_rgba(MODEL_COLORS["envelope"])[:3])


def test_a_collision_is_marked_on_the_trajectory_views(runs):
    kin, _ = runs
    hit = dataclasses.replace(kin, status="collision", detail="obstacles[0]")
    end = ending(hit)
    assert end == Ending(tuple(kin.state[-1, :3]), "collision: obstacles[0]")
    assert ending(kin) is None  # captured: nothing to mark
    assert ending(hit, Style(t1=float(kin.t[-1]) / 2)) is None  # it ends after the window
    s = kin.scenario
    fig = common.trajectory_views(
        s.workspace, s.target_ned, [Track(hit.model, hit.state[:, :3], None, end)], "t"
    )
    crosses = [ln for ax in fig.axes for ln in ax.get_lines() if ln.get_marker() == "X"]
    assert len(crosses) == 3  # perspective, top and side view
    top = [ln for ln in fig.axes[1].get_lines() if ln.get_marker() == "X"][0]
    assert np.allclose(top.get_xydata()[0], (end.p_ned[1], end.p_ned[0]))
    assert "collision: obstacles[0]" in fig.axes[0].get_legend_handles_labels()[1][-2]


def test_time_window_starts_every_time_axis_at_t0(runs, tmp_path):
    kin, env = runs
    t0, t1 = 0.5 * float(kin.t[-1]) + 1.0, float(env.t[-1]) - 1.0  # the twin ends in it
    style = Style(t0=t0, t1=t1)
    data = FlightFigureData.of(kin, env, style)
    fig = flight.comparison(data.kin, data.flight, data.deviation)
    common.time_window(fig, style)
    time_axes = [ax for ax in fig.axes if ax.get_xlabel() == "t [s]"]
    assert len(time_axes) == 3
    for ax in time_axes:
        assert ax.get_xlim() == pytest.approx((t0, t1))
    assert fig.axes[1].get_xlim()[0] < 0.0  # arc length is no time axis: left alone
    fig = flight.flight_tracking(data.flight)
    common.time_window(fig, style)
    assert all(ax.get_xlim() == pytest.approx((t0, t1)) for ax in fig.axes)  # shared x
    assert flight.draw_flight_figures(data, tmp_path)  # the whole set draws


def _inside(inner, outer, tol: float = 0.5) -> bool:
    return (
        inner.x0 >= outer.x0 - tol
        and inner.y0 >= outer.y0 - tol
        and inner.x1 <= outer.x1 + tol
        and inner.y1 <= outer.y1 + tol
    )


def test_rates_legend_sits_beside_the_data(runs):
    kin, env = runs
    for fig in (kinematic.kinematic_rates(kin), flight.flight_rates(prepared(env, Style()))):
        renderer = rendered(fig)
        ax = fig.axes[0]
        legend = ax.get_legend().get_window_extent(renderer)
        assert legend.x0 >= ax.get_window_extent(renderer).x1  # right of the plot area
        assert _inside(legend, fig.bbox)  # and not cut


def test_paired_scatter_log_axes_and_labels_that_fit():
    miss = [(1e-3 * (1 + i % 3), 10.0 * i + 1.0, "collision" if i % 2 else "captured")
            for i in range(8)]  # fmt: skip
    times = [(8.0 + i, 50.0 + 12 * i, "captured") for i in range(5)]
    names = ("kinematic twin of jsbsim:c172p", "jsbsim:c172p")
    fig = bf.paired_scatter(
        "a vs b",
        names,
        [("miss distance, closest approach (units)", miss), ("capture time (s)", times)],
    )
    left, right = fig.axes
    for collection in left.collections:  # each status its colour, none of a model's
        status = collection.get_label()
        assert same(collection.get_facecolor()[0], bf.status_color(status))
        assert not any(same(bf.status_color(status), c) for c in MODEL_COLORS.values())
    assert (left.get_xscale(), left.get_yscale()) == ("log", "log")
    assert (right.get_xscale(), right.get_yscale()) == ("linear", "linear")
    for ax in (left, right):
        assert ax.get_xlim() == ax.get_ylim()  # y = x is the diagonal
        line = [ln for ln in ax.get_lines() if ln.get_label() == "y = x"][0]
        assert np.allclose(line.get_xdata(), line.get_ydata())
    renderer = rendered(fig)
    boxes = [ax.xaxis.label.get_window_extent(renderer) for ax in fig.axes]
    assert boxes[0].x1 <= boxes[1].x0  # the x labels do not overlap
    for ax in fig.axes:
        for label in (ax.xaxis.label, ax.yaxis.label):
            assert _inside(label.get_window_extent(renderer), fig.bbox), label.get_text()


def test_distribution_labels_fit_the_figure():
    panels = [
        ("closest approach to the target (units)", lambda r: r["v"]),
        ("cross-track deviation from the kinematic path, RMS (units)", lambda r: r["v"]),
    ]
    rows = {"jsbsim:c172p": [{"v": float(v)} for v in range(10)]}
    fig = bf.distributions(panels, rows)
    renderer = rendered(fig)
    for ax in fig.axes:
        assert _inside(ax.xaxis.label.get_window_extent(renderer), fig.bbox)
        lo, hi = ax.get_xlim()
        for tick in ax.get_xticklabels():
            if tick.get_text() and lo <= tick.get_position()[0] <= hi:  # drawn
                assert _inside(tick.get_window_extent(renderer), fig.bbox), tick.get_text()
    patch = fig.axes[0].patches[0]  # the only model is the JSBSim one: its own colour
    assert same(patch.get_facecolor()[:3], to_rgba(MODEL_COLORS["jsbsim"])[:3])


class _Cycle:
    def __init__(self):
        self.me = self


def test_the_frozen_heap_leaves_the_live_objects_out_and_collects_what_dies_inside():
    assert gc.get_freeze_count() == 0
    before = _Cycle()
    died_before = weakref.ref(before)
    del before  # cyclic garbage made before: collected on entry
    with frozen_heap():
        assert died_before() is None
        assert gc.get_freeze_count() > 1000  # the libraries, the test session
        inside = _Cycle()
        died_inside = weakref.ref(inside)
        del inside
        release_memory()  # as after each figure
        assert died_inside() is None
    assert gc.get_freeze_count() == 0


def _laid_out() -> Figure:
    fig, ax = common.subplots(1, 2, figsize=(5, 3))
    ax[0].plot([0.0, 1.0, 2.0], [0.0, 1.0, 0.5], label="a")
    ax[1].set_title("a title")
    ax[0].legend()
    fig.tight_layout()
    return fig


def test_save_skips_the_layout_pass_tight_layout_leaves_and_draws_the_same_pixels(tmp_path):
    draws = []
    draw = Figure.draw

    def counted(fig, renderer):
        draws.append(fig)
        return draw(fig, renderer)

    with mock.patch.object(Figure, "draw", counted):
        _laid_out().savefig(tmp_path / "kept.png", dpi=60)  # the placeholder engine kept
        kept = len(draws)
        saved = common.save(_laid_out(), tmp_path / "saved.png", Style(dpi=60))
    assert (kept, len(draws) - kept) == (2, 1)
    assert saved.read_bytes() == (tmp_path / "kept.png").read_bytes()
