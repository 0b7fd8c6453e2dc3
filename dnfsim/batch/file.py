"""Batch files (TOML): which scenarios, which models, which parameter sweep.

A batch file names either scenario files or a seeded generator, the models to run and a
grid of parameter overrides::

    name = "robustness"
    seed = 2024
    models = ["kinematic", "jsbsim:c172p"]
    scenarios = ["../paper.toml", "fields/*.toml"]   # or a [generator] table
    [sweep]
    "navigation.k" = [3, 4, 5]
    "flight.bank" = ["coordinated", "paper"]

Cases are scenarios x sweep points; each case runs every model. Every problem raises
:class:`BatchError` with one line naming the file, the field and the problem.
"""

from __future__ import annotations

import glob
import itertools
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import nav
from fdm_bridge import BridgeError, load_profile
from nav.scenario import read_toml

SWEEP_TABLES = ("workspace", "target", "navigation", "control", "simulation", "flight")
_TOP_KEYS = ("name", "description", "seed", "models", "scenarios", "generator", "sweep")
_GENERATOR_KEYS = (
    "count", "base", "obstacles", "obstacle_radius", "min_gap", "start_region",
    "obstacle_region", "start_min_distance", "attitude_deg", "target",
)  # fmt: skip
_AXES = ("x", "y", "z")
_ATTITUDE_KEYS = ("bank", "elevation", "azimuth")
_MODEL_RE = re.compile(r"^(kinematic|jsbsim:[A-Za-z0-9_.-]+)$")

Scalar = int | float | str | bool
Range = tuple[float, float]


class BatchError(nav.InputError):
    """A batch file (or a batch output folder) is malformed; ``str(err)`` is one line."""


@dataclass(frozen=True)
class GeneratorSpec:
    """The ``[generator]`` table: random cluttered fields around a base scenario.

    Ranges are inclusive ``(min, max)``; a fixed value is a range with ``min == max``.
    ``start_region`` / ``obstacle_region`` are boxes ``{"x": range, "y": ..., "z": ...}``
    (default: the world's bounding box). ``min_gap`` is the smallest surface-to-surface gap
    between two obstacles, between an obstacle and the world boundary, and between the
    vehicle (its radius counted) at the start or the target and an obstacle or the boundary.
    ``target_position`` / ``target_azimuth_deg`` ``None`` keep the base scenario's target.
    """

    count: int
    base: nav.Scenario
    obstacles: tuple[int, int]
    obstacle_radius: Range
    min_gap: float
    start_region: dict[str, Range] | None
    obstacle_region: dict[str, Range] | None
    start_min_distance: float
    attitude_deg: dict[str, Range]
    target_position: tuple[float, float, float] | None
    target_azimuth_deg: Range | None


@dataclass(frozen=True)
class BatchSpec:
    """A validated batch file.

    Attributes
    ----------
    path : the batch file.
    text : its contents (hashed to recognise an output folder of the same batch).
    name, description, seed : top-level keys.
    models : model names, in file order.
    scenario_files : resolved scenario paths (empty when a generator is used).
    generator : the generator, or ``None``.
    sweep : ``"table.key"`` -> values, in file order (empty: one point, no overrides).
    """

    path: Path
    text: str
    name: str
    description: str
    seed: int
    models: tuple[str, ...]
    scenario_files: tuple[Path, ...]
    generator: GeneratorSpec | None
    sweep: dict[str, tuple[Scalar, ...]]

    def sweep_points(self) -> list[dict[str, Scalar]]:
        """The sweep grid as a list of ``{"table.key": value}`` (last key varies fastest)."""
        keys = list(self.sweep)
        return [dict(zip(keys, values, strict=True)) for values in
                itertools.product(*self.sweep.values())]  # fmt: skip


def overrides(point: dict[str, Scalar]) -> dict[str, dict[str, Scalar]]:
    """``{"navigation.k": 4}`` -> ``{"navigation": {"k": 4}}`` for ``Scenario.with_overrides``."""
    tables: dict[str, dict[str, Scalar]] = {}
    for key, value in point.items():
        table, name = key.split(".", 1)
        tables.setdefault(table, {})[name] = value
    return tables


class _Table:
    """Checked access to one table of a batch file; errors name the file and the field."""

    def __init__(self, where: str, prefix: str, data: Any, keys: tuple[str, ...]):
        self.where, self.prefix = where, prefix
        if not isinstance(data, dict):
            raise self.error("", "must be a table")
        for key in data:
            if key not in keys:
                raise self.error(key, f"unknown key (allowed: {', '.join(keys)})")
        self.data = data

    def field(self, key: str) -> str:
        return f"{self.prefix}.{key}" if self.prefix and key else self.prefix or key

    def error(self, key: str, problem: str) -> BatchError:
        return BatchError(f"{self.where}: {self.field(key)}: {problem}")

    def require(self, key: str) -> Any:
        if key not in self.data:
            raise self.error(key, "missing")
        return self.data[key]

    def integer(self, key: str, *, lo: int | None = None) -> int:
        value = self.require(key)
        if not isinstance(value, int) or isinstance(value, bool):
            raise self.error(key, f"expected an integer, got {value!r}")
        if lo is not None and value < lo:
            raise self.error(key, f"must be >= {lo}, got {value}")
        return value

    def number(self, key: str, default: float | None = None, *, lo: float = -math.inf) -> float:
        value = self.data.get(key, default)
        if not _is_number(value) or not math.isfinite(value) or value < lo:
            bound = f" >= {lo}" if lo > -math.inf else ""
            raise self.error(key, f"expected a finite number{bound}, got {value!r}")
        return float(value)

    def string(self, key: str, default: str | None = None) -> str:
        value = self.data.get(key, default)
        if not isinstance(value, str) or not value:
            raise self.error(key, f"expected a non-empty string, got {value!r}")
        return value

    def range(self, key: str, *, lo: float = -math.inf, scalar: bool = False) -> Range:
        """``[min, max]`` (or a single number when ``scalar``) with ``lo <= min <= max``."""
        value = self.require(key)
        if scalar and _is_number(value):
            value = [value, value]
        if (
            not isinstance(value, list)
            or len(value) != 2
            or not all(_is_number(v) and math.isfinite(v) for v in value)
            or not lo <= value[0] <= value[1]
        ):
            bound = f"{lo} <= " if lo > -math.inf else ""
            raise self.error(key, f"expected [min, max] with {bound}min <= max, got {value!r}")
        return float(value[0]), float(value[1])

    def box(self, key: str) -> dict[str, Range] | None:
        if key not in self.data:
            return None
        sub = _Table(self.where, self.field(key), self.data[key], _AXES)
        return {axis: sub.range(axis) for axis in _AXES if axis in sub.data}


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def load_batch(path: str | Path) -> BatchSpec:
    """Read and validate a batch file.

    Scenario files are only located here (globs resolved); they are loaded per case, so a
    scenario that fails validation is reported as that case's error.
    """
    path = Path(path)
    where = str(path)
    text, data = read_toml(path, BatchError)
    top = _Table(where, "", data, _TOP_KEYS)
    name = top.string("name")
    description = top.data.get("description", "")
    if not isinstance(description, str):
        raise top.error("description", f"expected a string, got {description!r}")
    seed = top.integer("seed", lo=0)
    models = _models(top)
    if ("scenarios" in data) == ("generator" in data):
        raise top.error("scenarios", "give exactly one of scenarios = [...] and [generator]")
    files: tuple[Path, ...] = ()
    generator = None
    if "scenarios" in data:
        files = _scenario_files(top, path.parent)
    else:
        generator = _generator(_Table(where, "generator", data["generator"], _GENERATOR_KEYS),
                               path.parent)  # fmt: skip
    sweep = _sweep(top)
    spec = BatchSpec(path, text, name, description, seed, models, files, generator, sweep)
    if generator is not None:
        for point in spec.sweep_points():
            try:
                generator.base.with_overrides(**overrides(point))
            except nav.InputError as err:
                raise BatchError(f"{where}: sweep: {point}: {err}") from None
    return spec


def _models(top: _Table) -> tuple[str, ...]:
    models = top.require("models")
    if not isinstance(models, list) or not models:
        raise top.error("models", f"expected a non-empty array of model names, got {models!r}")
    for model in models:
        if not isinstance(model, str) or not _MODEL_RE.match(model):
            raise top.error(
                "models", f'{model!r}: expected "kinematic" or "jsbsim:AIRCRAFT" (jsbsim:c172p)'
            )
    if len(set(models)) != len(models):
        raise top.error("models", f"duplicate model in {models}")
    for model in models:
        if model.startswith("jsbsim:"):
            try:
                load_profile(model.removeprefix("jsbsim:"))
            except BridgeError as err:
                raise top.error("models", f"{model!r}: {err}") from None
    return tuple(models)


def _scenario_files(top: _Table, folder: Path) -> tuple[Path, ...]:
    patterns = top.require("scenarios")
    if not isinstance(patterns, list) or not patterns:
        raise top.error("scenarios", f"expected a non-empty array of paths, got {patterns!r}")
    files: list[Path] = []
    for pattern in patterns:
        if not isinstance(pattern, str) or not pattern:
            raise top.error("scenarios", f"expected a path or glob, got {pattern!r}")
        matches = sorted(glob.glob(str(folder / pattern), recursive=True))
        if not matches:
            raise top.error("scenarios", f"{pattern!r} matches no file (relative to {folder})")
        files += [Path(m) for m in matches if Path(m) not in files]
    return tuple(files)


def _generator(gen: _Table, folder: Path) -> GeneratorSpec:
    base_path = folder / gen.string("base")
    try:
        base = nav.load_scenario(base_path)
    except nav.InputError as err:
        raise gen.error("base", str(err)) from None
    n_lo, n_hi = gen.range("obstacles", lo=0, scalar=True)
    if not (n_lo.is_integer() and n_hi.is_integer()):
        raise gen.error("obstacles", f"expected integer counts, got {gen.data['obstacles']!r}")
    r_lo, r_hi = gen.range("obstacle_radius", scalar=True)
    if r_lo <= 0:
        raise gen.error("obstacle_radius", f"radii must be > 0, got {r_lo}")
    attitude: dict[str, Range] = {}
    if "attitude_deg" in gen.data:
        att = _Table(gen.where, gen.field("attitude_deg"), gen.data["attitude_deg"],
                     _ATTITUDE_KEYS)  # fmt: skip
        attitude = {key: att.range(key, scalar=True) for key in _ATTITUDE_KEYS if key in att.data}
        elevation = attitude.get("elevation", (0.0, 0.0))
        if not -90 < elevation[0] <= elevation[1] < 90:
            raise att.error("elevation", f"must lie in (-90, 90) deg, got {list(elevation)}")
    position, azimuth = None, None
    if "target" in gen.data:
        tgt = _Table(gen.where, gen.field("target"), gen.data["target"],
                     ("position", "azimuth_deg"))  # fmt: skip
        if "position" in tgt.data:
            value = tgt.data["position"]
            if not (isinstance(value, list) and len(value) == 3 and all(map(_is_number, value))):
                raise tgt.error("position", f"expected 3 numbers, got {value!r}")
            position = tuple(float(v) for v in value)
        if "azimuth_deg" in tgt.data:
            azimuth = tgt.range("azimuth_deg", scalar=True)
    return GeneratorSpec(
        count=gen.integer("count", lo=1),
        base=base,
        obstacles=(int(n_lo), int(n_hi)),
        obstacle_radius=(r_lo, r_hi),
        min_gap=gen.number("min_gap", 0.0, lo=0.0),
        start_region=gen.box("start_region"),
        obstacle_region=gen.box("obstacle_region"),
        start_min_distance=gen.number("start_min_distance", 0.0, lo=0.0),
        attitude_deg=attitude,
        target_position=position,  # type: ignore[arg-type]
        target_azimuth_deg=azimuth,
    )


def _sweep(top: _Table) -> dict[str, tuple[Scalar, ...]]:
    raw = top.data.get("sweep", {})
    if not isinstance(raw, dict):
        raise top.error("sweep", "must be a table")
    flat: dict[str, Any] = {}
    for table, value in raw.items():  # both "navigation.k" = [...] and navigation.k = [...]
        if isinstance(value, dict):
            flat |= {f"{table}.{key}": v for key, v in value.items()}
        else:
            flat[table] = value
    sweep: dict[str, tuple[Scalar, ...]] = {}
    for key, values in flat.items():
        field = f"sweep.{key!r}"
        table, _, name = key.partition(".")
        if table not in SWEEP_TABLES or not name or "." in name:
            raise BatchError(
                f"{top.where}: {field}: expected a scenario key TABLE.KEY with TABLE one of "
                f"{', '.join(SWEEP_TABLES)}"
            )
        if (
            not isinstance(values, list)
            or not values
            or not all(isinstance(v, Scalar) and not isinstance(v, bool) for v in values)
        ):
            raise BatchError(
                f"{top.where}: {field}: expected a non-empty array of numbers or strings, "
                f"got {values!r}"
            )
        if len({(type(v), v) for v in values}) != len(values):
            raise BatchError(f"{top.where}: {field}: duplicate values in {values}")
        sweep[key] = tuple(values)
    return sweep
