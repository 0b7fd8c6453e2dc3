"""The suite's families: frozen, versioned scenario families sized for each aircraft.

A family file (``scenarios/suite/*.toml``, docs/suite.md) is a batch file's ``[generator]``
(and optional ``[sweep]``) written in the aircraft's own scales: lengths in turn radii
``R`` (its cruise speed over its turn-rate cap, :func:`fdm_bridge.setup.vehicle_limits`),
the world radius in ``R`` and the duration in turn times ``R / V``. With its ``seeds`` (one
for ``train``, one for ``test``), its case counts and an optional ``[levels]`` table (one
batch per value of one generator key), :func:`expand` turns it, for one aircraft, one split
and a list of rungs, into ordinary batch files: ``dnfsim suite`` runs them through the batch
machinery (:mod:`dnfsim.batch.run`), so a suite is a list of batches.

Sizing keeps every case flyable in altitude: the start is at the profile's trim altitude
(:func:`fdm_bridge.setup.geo_reference`), so a start ``z`` below the target is a climb; it
is clipped so that the target stays inside the measured climb table's altitude band and
below the ceiling (a positive sustained climb there), and at least
:data:`dnfsim.terrain.REACH_M` above the terrain, as is every obstacle's underside. The
generator draws scenario ``i`` from ``SeedSequence(seed).spawn(count)[i]``, so the ``quick``
cases are the first cases of the full split.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import tomli_w

import nav
from dnfsim import bundled
from dnfsim.batch.file import BatchError
from dnfsim.terrain import REACH_M
from fdm_bridge import AircraftProfile
from fdm_bridge.setup import climb_limits_of, vehicle_limits
from nav.scenario import read_toml
from nav.tomlcheck import Table

SUITE_VERSION = 1
"""The version of the shipped families (each file says the version it belongs to)."""
SUITE_DIR = bundled.SUITE_DIR
SPLITS = ("test", "train")
_KEYS = ("suite_version", "name", "description", "base", "world_radius", "duration", "cases",
         "seeds", "generator", "sweep", "levels")  # fmt: skip
LENGTH_KEYS = ("obstacle_radius", "min_gap", "start_min_distance")
"""Generator keys in turn radii (and the boxes ``start_region`` / ``obstacle_region`` and
``target.position``)."""
BOXES = ("start_region", "obstacle_region")


class SuiteError(BatchError):
    """A family file that is malformed or cannot be sized for an aircraft."""


@dataclass(frozen=True)
class Family:
    """A validated family file (its generator and sweep as written, in turn radii)."""

    path: Path
    name: str
    description: str
    base: Path
    world_radius: float
    duration: float
    cases: dict[str, int]
    seeds: dict[str, int]
    generator: dict[str, Any]
    sweep: dict[str, Any]
    levels: tuple[str, tuple[Any, ...]] | None


@dataclass(frozen=True)
class Scale:
    """An aircraft's scales: turn radius (units and m), turn time (s), the vertical room
    above and below the start (units) a target may use."""

    aircraft: str
    metres_per_unit: float
    turn_radius: float
    turn_radius_m: float
    turn_time_s: float
    up_room: float
    down_room: float


@dataclass(frozen=True)
class SizedBatch:
    """One batch of a family for one aircraft: ``family`` (with its level: ``clutter:4-6``),
    the batch file's text and the sized base scenario's text."""

    family: str
    aircraft: str
    seed: int
    batch_text: str
    base_text: str


def slug(text: str) -> str:
    """A folder name for a law or a family (``clutter:4-6`` -> ``clutter-4-6``; a law file
    -> its file name and object, ``gate_law.py-make``)."""
    if ".py:" in text:
        path, _, obj = text.rpartition(":")
        text = f"{Path(path).name}-{obj}"
    return re.sub(r"[^A-Za-z0-9.+-]+", "-", text).strip("-")


def family_paths(folder: Path = SUITE_DIR) -> list[Path]:
    """The family files of a folder (every ``*.toml`` but the base), sorted."""
    return sorted(p for p in folder.glob("*.toml") if "suite_version" in _peek(p))


def _peek(path: Path) -> dict[str, Any]:
    return tomllib.loads(path.read_text(encoding="utf-8"))


def load_family(path: Path) -> Family:
    """Read and check a family file."""
    where = str(path)
    _, data = read_toml(path, SuiteError)
    top = Table(where, "", data, _KEYS, SuiteError)
    version = top.integer("suite_version", within="[1, inf)")
    if version != SUITE_VERSION:
        raise top.fail("suite_version", f"this dnfsim runs suite version {SUITE_VERSION}, "
                       f"got {version}")  # fmt: skip
    cases = top.table("cases", (*SPLITS, "quick"), default={})
    seeds = top.table("seeds", SPLITS)
    levels = None
    if top.has("levels"):
        lv = top.table("levels", ("key", "values"))
        values = lv.require("values")
        if not isinstance(values, list) or not values:
            raise lv.got("values", "a non-empty array", values)
        levels = (lv.string("key"), tuple(values))
    return Family(
        path=path,
        name=top.string("name"),
        description=top.string("description"),
        base=path.parent / top.string("base"),
        world_radius=top.number("world_radius", within="(0, inf)"),
        duration=top.number("duration", within="(0, inf)"),
        cases={k: cases.integer(k, within="[1, inf)") for k in (*SPLITS, "quick")},
        seeds={k: seeds.integer(k, within="[0, inf)") for k in SPLITS},
        generator=top.table("generator", None).data,
        sweep=top.table("sweep", None, default={}).data,
        levels=levels,
    )


def scale_of(profile: AircraftProfile) -> Scale:
    """The aircraft's turn radius and turn time, and the vertical room of its targets."""
    mpu = profile.metres_per_unit
    lim = vehicle_limits(profile, mpu)
    trim = profile.trim.altitude_m
    top = math.inf
    table = profile.climb_table
    if table is not None:
        top = table.altitude_band_m[1]
        climbs = climb_limits_of(profile, "tecs")
        cruise = lim.cruise_speed * mpu
        while top > trim and climbs(cruise, 0.0, top)[1] <= 0.0:  # above the ceiling
            top -= 100.0
    return Scale(
        aircraft=profile.name,
        metres_per_unit=mpu,
        turn_radius=lim.min_turn_radius,
        turn_radius_m=lim.min_turn_radius * mpu,
        turn_time_s=lim.min_turn_radius / lim.cruise_speed,
        up_room=(top - trim) / mpu,
        down_room=(trim - REACH_M) / mpu,
    )


def _scaled(value: Any, r: float) -> Any:
    if isinstance(value, list):
        return [_scaled(v, r) for v in value]
    return round(float(value) * r, 6)


def _clip(span: list[float], lo: float, hi: float, what: str) -> list[float]:
    a, b = max(span[0], lo), min(span[1], hi)
    if a > b:
        raise SuiteError(f"{what}: no room: [{span[0]:g}, {span[1]:g}] outside "
                         f"[{lo:g}, {hi:g}] units")  # fmt: skip
    return [round(a, 6), round(b, 6)]


def sized_generator(family: Family, scale: Scale, vehicle_radius: float) -> dict[str, Any]:
    """The family's generator in the aircraft's units, its vertical ranges clipped to the
    aircraft's room (the start is at the trim altitude, the target at z = 0)."""
    where = f"{family.path}: generator (sized for {scale.aircraft})"
    r = scale.turn_radius
    gen = dict(family.generator)
    for key in LENGTH_KEYS:
        if key in gen:
            gen[key] = _scaled(gen[key], r)
    for key in BOXES:
        if key in gen:
            gen[key] = {axis: _scaled(span, r) for axis, span in gen[key].items()}
    if "target" in gen and "position" in gen["target"]:
        gen["target"] = gen["target"] | {"position": _scaled(gen["target"]["position"], r)}
    start_z = gen.get("start_region", {}).get("z", [0.0, 0.0])
    start_z = _clip(start_z, -scale.down_room, scale.up_room, f"{where}: start_region.z")
    if "start_region" in gen:
        gen["start_region"] = gen["start_region"] | {"z": start_z}
    if "obstacle_region" in gen and "z" in gen["obstacle_region"]:
        radius = gen.get("obstacle_radius", 0.0)
        r_max = max(radius) if isinstance(radius, list) else radius
        hi = start_z[0] + scale.down_room - r_max - vehicle_radius  # the underside's room
        box = gen["obstacle_region"]
        gen["obstacle_region"] = box | {"z": _clip(box["z"], -math.inf, hi,
                                                   f"{where}: obstacle_region.z")}  # fmt: skip
    return gen


def _sized_base(family: Family, scale: Scale) -> tuple[str, float]:
    """The base scenario with the world radius and the flight duration of this aircraft;
    and its vehicle radius."""
    try:
        base = nav.load_scenario(family.base)
    except nav.InputError as err:
        raise SuiteError(f"{family.path}: base: {err}") from None
    data = base.to_dict()
    data["workspace"] = data["workspace"] | {"radius": round(family.world_radius *
                                                             scale.turn_radius, 6)}  # fmt: skip
    data["flight"] = data.get("flight", {}) | {"duration": round(family.duration *
                                                                 scale.turn_time_s)}  # fmt: skip
    data["description"] = (
        f"{data.get('description', '')}\nSized for {scale.aircraft}: "
        f"R = {scale.turn_radius:.4g} units ({scale.turn_radius_m:.0f} m)."
    )
    return tomli_w.dumps(data), base.workspace.vehicle_radius


def _level_name(value: Any) -> str:
    if isinstance(value, list):
        return "-".join(f"{v:g}" for v in value)
    return f"{value:g}" if isinstance(value, float) else str(value)


def expand(
    family: Family,
    profile: AircraftProfile,
    aircraft: str,
    rungs: list[str],
    split: str = "test",
    quick: bool = False,
) -> list[SizedBatch]:
    """The batches of ``family`` for one aircraft (``aircraft``: how the models name it, a
    bundled name or an absolute profile path), one split, the given rungs; ``quick``: the
    first ``cases.quick`` cases of the split."""
    scale = scale_of(profile)
    base_text, vehicle_radius = _sized_base(family, scale)
    generator = sized_generator(family, scale, vehicle_radius)
    count = family.cases["quick"] if quick else family.cases[split]
    key, values = family.levels or (None, (None,))
    out = []
    for value in values:
        name = family.name if key is None else f"{family.name}:{_level_name(value)}"
        gen = generator | {"count": count, "base": "base.toml"}
        if key is not None:
            gen[key] = _scaled(value, scale.turn_radius) if key in LENGTH_KEYS else value
        batch = {
            "name": f"{name.replace(':', '-')}-{scale.aircraft}-{split}",
            "description": f"suite v{SUITE_VERSION} family {name} ({split} seeds) on "
            f"{scale.aircraft}: {family.description}",
            "seed": family.seeds[split],
            "models": [f"{rung}:{aircraft}" for rung in rungs],
            "generator": gen,
        }
        if family.sweep:
            batch["sweep"] = family.sweep
        out.append(SizedBatch(name, scale.aircraft, family.seeds[split], tomli_w.dumps(batch),
                              base_text))  # fmt: skip
    return out


def with_safety(sized: SizedBatch) -> SizedBatch:
    """The same batch flown under the runtime safety layer: its base scenario with
    ``control.safety = "backup"`` (the profile's margin); the same cases."""
    data = tomllib.loads(sized.base_text)
    data["control"] = data.get("control", {}) | {"safety": "backup"}
    return replace(sized, base_text=tomli_w.dumps(data))


def write_batch(sized: SizedBatch, folder: Path) -> Path:
    """Write the batch file and its base scenario into ``folder``; the batch file's path."""
    folder.mkdir(parents=True, exist_ok=True)
    for name, text in (("base.toml", sized.base_text), ("batch.toml", sized.batch_text)):
        path = folder / name
        if not path.exists() or path.read_text() != text:
            path.write_text(text)
    return folder / "batch.toml"
