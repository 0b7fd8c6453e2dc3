"""Golden masters: whole runs compared with stored results (``make golden`` writes them).

Each case (:data:`CASES`) is one ``dnfsim run`` as a user makes it (:func:`dnfsim.runner.
run_case`, no log, no figures): the demo, one short flight per bundled profile, and one
ladder run in wind. Its golden file ``tests/golden/NAME.json`` holds the key numbers of
``summary.json`` (:data:`NUMBERS`: statuses, times, capture errors, path lengths,
clearances, path metrics) and each model's path from ``track.json``, decimated to
:data:`TRACK_POINTS` points. The test (``tests/test_golden.py``) flies the case again and
compares, at the tolerances of :data:`TOLERANCES` (docs/testing.md says why each).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from unittest import mock

import orjson

import nav
from dnfsim.ladder.identify import CACHE_ENV
from dnfsim.runner import run_case

ROOT = Path(__file__).resolve().parents[2]
GOLDEN = Path(__file__).resolve().parent
TRACK_POINTS = 40  # per model: a point every ~10 s of a 400 s flight


@dataclass(frozen=True)
class Case:
    """One golden run: a bundled scenario, its ``--set`` overrides, the aircraft, ladder."""

    name: str
    scenario: str
    aircraft: str
    overrides: dict[str, dict[str, Any]]
    ladder: bool = False

    def run(self, out: Path, *, fresh_cache: bool = True) -> dict:
        """Fly the case into ``out``; its golden record (:func:`record`). ``fresh_cache``:
        the aircraft identified afresh into ``out`` (``make golden``); else in the cache
        ``DNFSIM_CACHE_DIR`` names (the test session's own, empty at its start)."""
        s = nav.load_scenario(ROOT / "scenarios" / f"{self.scenario}.toml")
        if self.overrides:
            s = s.with_overrides(**self.overrides)
        fresh = {CACHE_ENV: str(out / "cache")} if fresh_cache else {}
        with mock.patch.dict(os.environ, fresh):
            summary = run_case(s, f"jsbsim:{self.aircraft}", out, log=False, ladder=self.ladder)
        return record(summary, orjson.loads((out / "track.json").read_bytes()))


SHORT = {"flight": {"duration": 60.0}}
WIND = {"environment": {"wind_speed_mps": 5.0, "wind_from_deg": 270.0}}
CASES: dict[str, Case] = {
    c.name: c
    for c in (
        Case("demo", "paper", "c172p", {}),  # `make demo`
        *(Case(f"approach-{a}", "c172p-approach", a, SHORT)
          for a in ("c172p", "J3Cub", "t6texan2", "f16")),
        Case("ladder-wind", "c172p-approach", "c172p", WIND, ladder=True),
    )
}  # fmt: skip
"""Every golden case by name (``tests/golden/NAME.json``)."""

SECTION_NUMBERS = (
    "status", "t_end", "capture.t", "capture.heading_error_deg", "capture.gamma_error_deg",
    "closest_approach.distance", "closest_approach.t", "path_length", "final_distance",
    "min_clearance.obstacles", "min_clearance.boundary", "v_metrics.increase_s",
    "max_abs_bank_deg", "max_load_factor", "altitude_change_m", "optimality.flown_length",
)  # fmt: skip
COMPARISON_NUMBERS = ("cross_track_max", "cross_track_rms", "hausdorff", "frechet",
                      "aligned_time_rms", "capture_time_ratio")  # fmt: skip
MODEL_SECTIONS = ("kinematic", "kinematic_drift", "envelope", "reduced", "jsbsim")
NUMBERS = (SECTION_NUMBERS, COMPARISON_NUMBERS)
"""The keys kept of each model's section and of ``comparison`` (those a section has)."""


def _get(section: dict, dotted: str) -> Any:
    value: Any = section
    for key in dotted.split("."):
        if not isinstance(value, dict) or key not in value:
            return _MISSING
        value = value[key]
    return value


_MISSING = object()


def record(summary: dict, tracks: dict[str, list[list[float]]]) -> dict:
    """A run's golden record: the kept numbers by ``SECTION/KEY`` and the decimated paths."""
    numbers: dict[str, Any] = {}
    for name in MODEL_SECTIONS:
        if name in summary:
            for key in SECTION_NUMBERS:
                value = _get(summary[name], key)
                if value is not _MISSING:
                    numbers[f"{name}/{key}"] = value
    for name in ("comparison", "comparison_drift"):
        for key in COMPARISON_NUMBERS:
            value = _get(summary.get(name, {}), key)
            if value is not _MISSING:
                numbers[f"{name}/{key}"] = value
    for row in summary.get("ladder", []):
        model = row["model"]
        numbers[f"ladder/{model}/status"] = row["status"]
        numbers[f"ladder/{model}/vs_jsbsim.cross_track_rms"] = row["vs_jsbsim"]["cross_track_rms"]
    step = {m: max(1, -(-len(p) // TRACK_POINTS)) for m, p in tracks.items()}
    paths = {m: p[:: step[m]] + [p[-1]] for m, p in tracks.items()}
    return {"numbers": numbers, "tracks": paths}


@dataclass(frozen=True)
class Tolerance:
    """``|actual - golden| <= abs + rel * |golden|``."""

    abs: float
    rel: float = 0.0


TOLERANCES: dict[str, Tolerance] = {
    "time": Tolerance(0.051),  # s: one guidance sample (20 Hz) of a threshold crossing
    "angle": Tolerance(0.01),  # deg
    "length": Tolerance(1e-3, 1e-6),  # workspace units (3.6 cm at 36 m per unit)
    "metres": Tolerance(0.05, 1e-6),  # m
    "ratio": Tolerance(1e-5, 1e-6),  # load factor, time ratio
    "track": Tolerance(1e-3),  # units, each coordinate of each kept path point
}
"""What each kind of number may move by (docs/testing.md, "Golden masters", says why)."""


def kind_of(key: str) -> str:
    """The tolerance class of a ``SECTION/KEY`` number."""
    leaf = key.rsplit("/", 1)[-1]
    if leaf.endswith(("_deg", "deg")):
        return "angle"
    if leaf.endswith("_m"):
        return "metres"
    if leaf in ("t_end", "capture.t", "closest_approach.t", "v_metrics.increase_s"):
        return "time"
    if leaf in ("max_load_factor", "capture_time_ratio"):
        return "ratio"
    return "length"


def differences(golden: dict, actual: dict) -> list[str]:
    """Every number or path point of ``actual`` off ``golden`` beyond its tolerance (and
    every key one has and the other not), one line each; empty when they agree."""
    out = []
    g, a = golden["numbers"], actual["numbers"]
    for key in sorted(set(g) | set(a)):
        if key not in g or key not in a:
            out.append(f"{key}: only in the {'golden' if key in g else 'new'} record")
            continue
        out += [f"{key}: {m}" for m in _mismatches(g[key], a[key], TOLERANCES[kind_of(key)])]
    tol = TOLERANCES["track"]
    for model in sorted(set(golden["tracks"]) | set(actual["tracks"])):
        gp, ap = golden["tracks"].get(model), actual["tracks"].get(model)
        if gp is None or ap is None or len(gp) != len(ap):
            out.append(f"track {model}: {len(gp or [])} golden points, {len(ap or [])} new")
            continue
        worst = max(abs(x - y) for p, q in zip(gp, ap, strict=True)
                    for x, y in zip(p, q, strict=True))  # fmt: skip
        if worst > tol.abs:
            out.append(f"track {model}: a point {worst:.4g} units off (tolerance {tol.abs})")
    return out


def _mismatches(golden: Any, actual: Any, tol: Tolerance) -> list[str]:
    if isinstance(golden, list) and isinstance(actual, list) and len(golden) == len(actual):
        return [m for x, y in zip(golden, actual, strict=True) for m in _mismatches(x, y, tol)]
    numbers = (int, float)
    if isinstance(golden, numbers) and isinstance(actual, numbers) and not isinstance(golden, bool):
        if math.isclose(golden, actual, rel_tol=0.0, abs_tol=tol.abs + tol.rel * abs(golden)):
            return []
        return [f"{actual!r}, golden {golden!r} (tolerance {tol.abs} + {tol.rel} x |golden|)"]
    return [] if golden == actual else [f"{actual!r}, golden {golden!r}"]


def path(name: str) -> Path:
    """The golden file of case ``name``."""
    return GOLDEN / f"{name}.json"
