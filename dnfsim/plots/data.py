"""What figures are made of, without matplotlib: the figure style, the decimated copies of
long runs, and giving memory back between a run and its figures."""

from __future__ import annotations

import contextlib
import ctypes
import dataclasses
import gc
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np

import nav


@dataclass(frozen=True)
class Style:
    """How figures are written: file format, resolution, the time window shown, and the
    most points a series is drawn with (longer runs are drawn decimated, every n-th sample:
    the metrics use every sample; a window of ``--t0 .. --t1`` shows the detail)."""

    fmt: str = "png"
    dpi: int = 110
    t0: float | None = None
    t1: float | None = None
    max_points: int = 5_000


DEFAULT_STYLE = Style()
R = TypeVar("R")
COLLISION_STATUSES = ("collision", "ground")
"""Statuses whose run ends on a surface (an obstacle, the boundary, the ground): the last
sample is marked on the trajectory figures."""


@dataclass(frozen=True)
class Ending:
    """Where and how a run ended on a surface: its last position (units NED) and what it
    hit (``collision: obstacles[1]``, ``ground: ground contact at t = ...``)."""

    p_ned: tuple[float, float, float]
    what: str


def ending(result: Any, style: Style = DEFAULT_STYLE) -> Ending | None:
    """The collision point of a full (not yet cut) run, if it ended on a surface
    (:data:`COLLISION_STATUSES`) inside the style's time window; else ``None``."""
    t_end = float(result.t[-1])
    inside = (style.t0 is None or style.t0 <= t_end) and (style.t1 is None or t_end <= style.t1)
    if result.status not in COLLISION_STATUSES or not inside:
        return None
    p = result.n[-1, :3]
    return Ending((float(p[0]), float(p[1]), float(p[2])), f"{result.status}: {result.detail}")


def prepared(result: R, style: Style, required: bool = True) -> R:
    """``result`` cut to the style's time window and decimated to at most
    ``style.max_points`` samples (copies of every n-th sample and the last: what figures
    need of a long run, without holding on to the run).
    A run with no sample in the window is an error when ``required``, else it keeps the
    sample nearest to the window (a twin that ended before it)."""
    t = result.t  # type: ignore[attr-defined]
    lo = 0 if style.t0 is None else int(np.searchsorted(t, style.t0, side="left"))
    hi = len(t) if style.t1 is None else int(np.searchsorted(t, style.t1, side="right"))
    if hi - lo < 1:
        if required:
            raise nav.InputError(
                f"--t0 {style.t0} --t1 {style.t1}: no sample in that window "
                f"(the run spans {t[0]:g} .. {t[-1]:g} s)"
            )
        lo = min(lo, len(t) - 1)
        hi = lo + 1
    step = max(1, -(-(hi - lo) // style.max_points))
    index = np.r_[np.arange(lo, hi, step), hi - 1] if (hi - 1 - lo) % step else slice(lo, hi, step)
    changes: dict[str, Any] = {}
    for f in dataclasses.fields(result):  # type: ignore[arg-type]
        value = getattr(result, f.name)
        if isinstance(value, np.ndarray) and value.ndim and len(value) == len(t):
            changes[f.name] = np.array(value[index])  # a copy: the full run can go
    return dataclasses.replace(result, **changes)  # type: ignore[type-var]


def release_memory() -> None:
    """Collect garbage and give the freed heap back to the system (glibc's malloc_trim;
    elsewhere only the collection)."""
    gc.collect()
    with contextlib.suppress(AttributeError, OSError):
        ctypes.CDLL(None).malloc_trim(0)


@contextlib.contextmanager
def frozen_heap() -> Iterator[None]:
    """The objects alive on entry (the libraries, the run's data) left out of the garbage
    collections inside (``gc.freeze``): the collection after each figure
    (:func:`release_memory`) then walks only what was made since; the automatic
    collections take them back on exit. A full collection walks about 80 000 objects after
    a run, 26-55 ms here: 0.3-0.4 s of a run's eight figures, 0.08 s frozen
    (``benchmarks/bench_figures.py``)."""
    release_memory()
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()  # the automatic collections take them again


@dataclass(frozen=True)
class FlightFigureData:
    """What the figures of a closed-loop run draw: both runs cut to the style's window and
    decimated (copies: the full runs need not stay in memory while figures are drawn), and
    the cross-track deviation of the flown path computed on the full runs."""

    kin: nav.KinematicResult
    flight: Any  # fdm_bridge.flight_result.FlightResult
    deviation: tuple[np.ndarray, np.ndarray, np.ndarray]  # t, distance, below (units)
    style: Style
    kin_end: Ending | None = None  # where each run ended on a surface (:func:`ending`)
    flight_end: Ending | None = None

    @classmethod
    def of(cls, kin: nav.KinematicResult, flight, style: Style = DEFAULT_STYLE) -> FlightFigureData:
        from dnfsim.compare import deviation

        dist, below = deviation(kin, flight)
        small = prepared(flight, style)
        keep = np.isin(flight.t, small.t)
        return cls(
            prepared(kin, style, required=False),
            small,
            (flight.t[keep], dist[keep], below[keep]),
            style,
            ending(kin, style),
            ending(flight, style),
        )
