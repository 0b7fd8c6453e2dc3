"""The mapping between result objects and MCAP channels: one table per model.

A model's table (:class:`ModelSpec`) lists its channels; each channel lists its fields, and
each field names the result array (and the column of it) it carries. The same table drives
both directions:

* writing: a *sample row* (a mapping from result attribute to that attribute's value at one
  sample, e.g. ``{"state": n, "v": cmd.v, ...}``) becomes one JSON message per channel
  (:func:`messages_for_sample`);
* reading: the channel columns (:func:`dnfsim.log.reader.load_channels`) become the result
  arrays again (:func:`result_from_channels`), bit-equal to the live ones (orjson writes the
  shortest repr of every float64, which parses back to the same float).

Every message carries ``t`` (simulation time, s). Non-finite floats are written as JSON
``null`` (orjson's rule) and read back as NaN.

Adding a model is adding one :class:`ModelSpec` to :data:`MODELS`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import orjson

import nav
import nav.finish
from dnfsim.models import RUNGS
from fdm_bridge import samples
from nav.result import command_row

_JSON_OPTS = orjson.OPT_SERIALIZE_NUMPY


@dataclass(frozen=True)
class Field:
    """One JSON key of a channel and the result array it belongs to.

    Attributes
    ----------
    key : JSON key in the message (and column name in :func:`load_channels`).
    attr : attribute of the result object (a numpy array, one row per sample).
    col : column of a 2-D ``attr``; ``None`` for a 1-D ``attr`` (a scalar per sample);
        ``-1`` for "the whole row as a JSON array" (e.g. one clearance per obstacle).
    unit : unit, for the schema's description.
    description : what the value is.
    frame, origin : the frame of the value and where it comes from (a flight's fields:
        :mod:`fdm_bridge.samples`; for the docs' tables, not in the log).
    """

    key: str
    attr: str
    col: int | None
    unit: str
    description: str
    frame: str = ""
    origin: str = ""

    @property
    def is_array(self) -> bool:
        """True when the field is a JSON array (the whole row of ``attr``)."""
        return self.col == -1


@dataclass(frozen=True)
class ChannelSpec:
    """One MCAP channel of a model: topic, schema name and fields (``t`` is implicit)."""

    topic: str
    schema_name: str
    description: str
    fields: tuple[Field, ...]

    def schema(self) -> dict[str, Any]:
        """The JSON Schema (draft 2020-12) of this channel's messages."""
        number = {"type": ["number", "null"]}
        props: dict[str, Any] = {
            "t": {"type": "number", "description": "simulation time, s"},
        }
        for f in self.fields:
            desc = f"{f.description} ({f.unit})" if f.unit else f.description
            if f.is_array:
                props[f.key] = {"type": "array", "items": number, "description": desc}
            else:
                props[f.key] = {**number, "description": desc}
        return {
            "$schema": "https://json-schema.org/draft/2020-12/schema",
            "title": self.schema_name,
            "description": self.description,
            "type": "object",
            "properties": props,
            "required": list(props),
            "additionalProperties": False,
        }

    def schema_bytes(self) -> bytes:
        """:meth:`schema` encoded for the MCAP schema record."""
        return orjson.dumps(self.schema())

    @cached_property
    def plan(self) -> tuple[tuple[str, str, int | None], ...]:
        """``(key, attr, col)`` of every field, for :func:`messages_for_sample`."""
        return tuple((f.key, f.attr, f.col) for f in self.fields)


@dataclass(frozen=True)
class Pose:
    """Where a model keeps its pose in a sample row (for frames, scenes and ACMI tracks).

    Attributes
    ----------
    position : (attr, first column) of the NED position x, y, z.
    attitude : (attr, first column) of roll (bank), pitch (elevation), yaw (azimuth), rad.
    in_units : True when the position is in workspace units, False when in metres.
    geodetic : (attr, first column) of latitude (rad), longitude (rad), altitude (m), when
        the model has them.
    """

    position: tuple[str, int]
    attitude: tuple[str, int]
    in_units: bool
    geodetic: tuple[str, int] | None = None


@dataclass(frozen=True)
class ModelSpec:
    """All channels of one model and how to rebuild its result object.

    ``build(scenario, status, detail, metadata, **arrays)`` makes the result from the log's
    metadata records and every attribute named by a field, as an array. ``body_frame`` and
    ``color`` are the Foxglove frame and the colour of the vehicle and its path.
    """

    name: str
    channels: tuple[ChannelSpec, ...]
    build: Callable[..., Any]
    pose: Pose
    body_frame: str
    color: tuple[float, float, float, float] = (0.2, 0.5, 1.0, 1.0)

    @property
    def topics(self) -> tuple[str, ...]:
        """The topics of this model, in table order."""
        return tuple(c.topic for c in self.channels)


def _fields(attr: str, unit: str, *names_descriptions: tuple[str, str]) -> tuple[Field, ...]:
    """Fields for the consecutive columns 0, 1, ... of ``attr``."""
    return tuple(
        Field(key, attr, i, unit, desc) for i, (key, desc) in enumerate(names_descriptions)
    )


def _columns(attr: str, *keys_units_descriptions: tuple[str, str, str]) -> tuple[Field, ...]:
    """Fields for the consecutive columns 0, 1, ... of ``attr``, each with its own unit."""
    return tuple(
        Field(key, attr, i, unit, desc)
        for i, (key, unit, desc) in enumerate(keys_units_descriptions)
    )


def _clearance_channel(model: str, schema_name: str, step: str) -> ChannelSpec:
    """``/<model>/clearance``: the smallest surface clearances over each step."""
    return ChannelSpec(
        f"/{model}/clearance",
        schema_name,
        f"Smallest surface clearance over the {step} ending at the sample (workspace units)",
        (
            Field("obstacles", "clearance_obstacles", -1, "units", "per obstacle"),
            Field("boundary", "clearance_boundary", None, "units", "world boundary"),
        ),
    )


def _kinematic_builder(model: str) -> Callable[..., Any]:
    def build(scenario, status, detail, metadata, **arrays):
        from nav.finish import finish_line

        params = {k: orjson.loads(v) for k, v in metadata.get("dnfsim.parameters", {}).items()}
        finish = params.get("finish_line")
        finish = finish_line(scenario) if finish is None else nav.finish.FinishLine(**finish)
        wind = tuple(params.get("wind_units", {}).get(model, (0.0, 0.0, 0.0)))
        # the run's set-up (a log written without one: nav.simulate's default duration)
        duration = (params.get("setup") or {}).get("duration_s", scenario.simulation.duration)
        return nav.KinematicResult(scenario=scenario, status=status, detail=detail,
                                   finish=finish, model=model, wind_units=wind,
                                   law_name=params.get("law", ""), duration=duration,
                                   **arrays)  # fmt: skip

    return build


KINEMATIC = ModelSpec(
    name="kinematic",
    channels=(
        ChannelSpec(
            "/kinematic/state",
            "dnfsim.KinematicState",
            "Kinematic vehicle state n = [x, y, z, phi1, phi2, phi3] (eq. 2), angles unwrapped",
            _fields("state", "units", ("x", "NED north"), ("y", "NED east"), ("z", "NED down"))
            + tuple(
                Field(k, "state", 3 + i, "rad", d)
                for i, (k, d) in enumerate(
                    (("phi1", "bank"), ("phi2", "elevation"), ("phi3", "azimuth"))
                )
            ),
        ),
        ChannelSpec(
            "/kinematic/command",
            "dnfsim.KinematicCommand",
            "Control law of eq. (4) at the sample, held until the next sample",
            (
                Field("u", "inputs", 0, "units/s", "forward speed after the cap"),
                Field("omega1", "inputs", 1, "rad/s", "bank rate"),
                Field("omega2", "inputs", 2, "rad/s", "elevation rate"),
                Field("omega3", "inputs", 3, "rad/s", "azimuth rate"),
            )
            + _fields(
                "phi_d",
                "rad",
                ("phi1_d", "desired bank"),
                ("phi2_d", "desired elevation"),
                ("phi3_d", "desired azimuth"),
            )
            + (Field("V", "v", None, "", "navigation function V, eq. (3)"),)
            + _fields(
                "grad_v",
                "1/units",
                ("dV_dx", "dV/dx (NED north)"),
                ("dV_dy", "dV/dy (NED east)"),
                ("dV_dz", "dV/dz (NED down)"),
            )
            + (Field("u_raw", "u_raw", None, "units/s", "u of eq. (4a) before the cap"),),
        ),
        _clearance_channel("kinematic", "dnfsim.KinematicClearance", "step"),
    ),
    build=_kinematic_builder("kinematic"),
    pose=Pose(position=("state", 0), attitude=("state", 3), in_units=True),
    body_frame="kinematic_body",
)


def _flight_builder(kind: str) -> Callable[..., Any]:
    """A FlightResult of ``kind`` from its arrays, the stored profile text and the run's
    parameters."""

    def build(scenario, status, detail, metadata, **arrays):
        from fdm_bridge.flight_result import FlightResult, as_stored
        from fdm_bridge.profile import profile_from_text
        from fdm_bridge.setup import Setup

        params = {k: orjson.loads(v) for k, v in metadata.get("dnfsim.parameters", {}).items()}
        name = params.get("aircraft", "aircraft")
        profile = profile_from_text(metadata["dnfsim.aircraft"]["text"], Path(f"{name}.toml"))
        arrays = as_stored(arrays)
        end = metadata.get(f"dnfsim.end.{kind}", {})
        setup = Setup.of(scenario, profile, params.get("law"))  # the run's, from its inputs
        safety = orjson.loads(end["safety"]) if "safety" in end else None
        return FlightResult(scenario=scenario, profile=profile,
                            metres_per_unit=float(params["metres_per_unit"]), status=status,
                            detail=detail, start_note=end.get("start_note") or None,
                            autopilot=params.get("autopilot", {}).get(kind, "none"),
                            finish=setup.finish, kind=kind, setup=setup,
                            law_name=params.get("law", ""),
                            safety_measured=safety,
                            **arrays)  # fmt: skip

    return build


_FLIGHT_CHANNELS = {
    "state": (
        "dnfsim.AircraftState",
        "The {what} at the guidance sample (SI, rad; NED about the workspace centre)",
    ),
    "command": (
        "dnfsim.GuidanceCommand",
        "The law evaluated on what the sensors told it (workspace units)",
    ),
    "reference": (
        "dnfsim.InnerLoopReference",
        "Inner-loop references, surface commands and the active translations (1 = on)",
    ),
    "sensed": (
        "dnfsim.SensedState",
        "What the law and the guidance adapter saw (the true state without sensors)",
    ),
}
"""A flight's sample channels (:data:`fdm_bridge.samples.CHANNELS`): schema name, what."""
assert tuple(_FLIGHT_CHANNELS) == samples.CHANNELS


def _where(name: str) -> tuple[str, int]:
    """(result attribute, column in it) of the sample column ``name``."""
    column = next(c for c in samples.COLUMNS if c.name == name)
    return column.attr, samples.ATTRS[column.attr].index(column)


def _col(column: samples.Column) -> int | None:
    """The column of a 2-D result attribute ``column`` is in, ``None`` for a 1-D one."""
    cols = samples.ATTRS[column.attr]
    return None if len(cols) == 1 else cols.index(column)


def _schema_fields(channel: str) -> tuple[Field, ...]:
    """The fields of a flight's ``channel``: its sample columns, in schema order."""
    return tuple(
        Field(c.key, c.attr, _col(c), c.unit, c.description, c.frame, c.origin)
        for c in samples.COLUMNS
        if c.channel == channel
    )


def flight_spec(kind: str, body_frame: str, color: tuple[float, float, float, float]) -> ModelSpec:
    """The channels of a flight through the guidance adapter: ``/<kind>/state``, ``command``,
    ``reference``, ``sensed``, ``clearance`` (``kind``: ``jsbsim``, ``envelope``,
    ``reduced``; a point mass logs NaN, JSON null, for what it does not model)."""
    what = "JSBSim aircraft" if kind == "jsbsim" else f"{kind} rung (point mass)"
    return ModelSpec(
        name=kind,
        channels=tuple(
            ChannelSpec(
                f"/{kind}/{channel}",
                schema_name,
                description.format(what=what),
                _schema_fields(channel),
            )  # fmt: skip
            for channel, (schema_name, description) in _FLIGHT_CHANNELS.items()
        )
        + (_clearance_channel(kind, "dnfsim.FlightClearance", "guidance step"),),
        build=_flight_builder(kind),
        pose=Pose(
            position=_where("north_m"),
            attitude=_where("phi_rad"),
            in_units=False,
            geodetic=_where("lat_rad"),
        ),
        body_frame=body_frame,
        color=color,
    )


JSBSIM = flight_spec("jsbsim", "aircraft_body", (1.0, 0.5, 0.1, 1.0))
ENVELOPE = flight_spec("envelope", "envelope_body", (0.2, 0.7, 0.3, 1.0))
REDUCED = flight_spec("reduced", "reduced_body", (0.6, 0.3, 0.8, 1.0))
KINEMATIC_DRIFT = dataclasses.replace(
    KINEMATIC,
    name="kinematic-drift",
    channels=tuple(
        dataclasses.replace(c, topic=c.topic.replace("/kinematic/", "/kinematic-drift/"))
        for c in KINEMATIC.channels
    ),
    build=_kinematic_builder("kinematic-drift"),
    body_frame="kinematic_drift_body",
    color=(0.4, 0.8, 1.0, 1.0),
)

_SPECS = {spec.name: spec for spec in (KINEMATIC, KINEMATIC_DRIFT, ENVELOPE, REDUCED, JSBSIM)}
MODELS: dict[str, ModelSpec] = {
    name: _SPECS[name] for name in (RUNGS[0], "kinematic-drift", *RUNGS[1:])
}
"""Every model a log may hold, by name: the registry's rungs in order
(:data:`dnfsim.models.RUNGS`), the drifting twin after the kinematic one."""
assert set(_SPECS) == set(MODELS)  # a spec for every rung of the registry, and no other


def kinematic_row(
    n: Sequence[float],
    cmd: Sequence[float],
    clear_obs: Sequence[float],
    clear_bound: float,
) -> dict[str, Any]:
    """The sample row of one ``nav.simulate`` observer call (see the module docstring):
    the command's values by result array (:data:`nav.result.COMMAND_ARRAYS`)."""
    return {
        "state": n,
        **command_row(cmd),
        "clearance_obstacles": clear_obs,
        "clearance_boundary": clear_bound,
    }


def result_arrays(model: ModelSpec, result: Any) -> dict[str, np.ndarray]:
    """The arrays of a result object that ``model``'s channels log (``t`` included): what
    :meth:`dnfsim.log.writer.RunLog.flown` takes."""
    attrs = {"t"} | {f.attr for c in model.channels for f in c.fields}
    return {attr: getattr(result, attr) for attr in attrs}


def shortest_decimals(values: np.ndarray) -> np.ndarray:
    """float32 ``values`` as float64 arrays of their shortest decimals: ``float32(x)``
    again, which orjson writes as ``0.3`` where the float32 itself, widened, would be
    ``0.30000001192092896``: a flight's channels 36 % smaller after zstd (the whole
    ``make demo`` log 7.63 -> 6.45 MB). Readers get the same float32 back
    (:func:`fdm_bridge.flight_result.as_stored`). NaN stays NaN."""
    widened = orjson.loads(
        orjson.dumps(np.ascontiguousarray(values, dtype=np.float32), option=_JSON_OPTS)
    )
    return np.array(widened, dtype=float).reshape(np.shape(values))


def rows_of_arrays(
    model: ModelSpec, arrays: Mapping[str, np.ndarray]
) -> Iterator[tuple[float, dict[str, Any]]]:
    """The ``(t, row)`` sample rows of a whole result's arrays (:func:`result_arrays`), as
    its observer would have streamed them (flags as 0/1, NaN as JSON null)."""
    attrs = {f.attr for c in model.channels for f in c.fields}
    columns = {
        attr: (shortest_decimals(arrays[attr]) if arrays[attr].dtype == np.float32
               else np.asarray(arrays[attr], dtype=float)).tolist()
        for attr in attrs
    }  # fmt: skip
    for i, t in enumerate(np.asarray(arrays["t"], dtype=float).tolist()):
        yield t, {attr: column[i] for attr, column in columns.items()}


def messages_for_sample(
    model: ModelSpec, t: float, row: Mapping[str, Any]
) -> list[tuple[str, bytes]]:
    """Encode one sample row as ``[(topic, JSON bytes), ...]``, one per channel of ``model``."""
    out = []
    dumps = orjson.dumps
    for ch in model.channels:
        msg: dict[str, Any] = {"t": t}
        for key, attr, col in ch.plan:
            value = row[attr]
            msg[key] = value if col is None else list(value) if col == -1 else value[col]
        out.append((ch.topic, dumps(msg, option=_JSON_OPTS)))
    return out


def arrays_from_channels(
    model: ModelSpec, channels: Mapping[str, Mapping[str, np.ndarray]]
) -> dict[str, np.ndarray]:
    """The result arrays of ``model`` (``t`` included) from the columns of its channels.

    Channels of different lengths (a log cut between two messages of one sample) are cut to
    the shortest.
    """
    n = min(len(channels[ch.topic]["t"]) for ch in model.channels)
    arrays: dict[str, np.ndarray] = {"t": channels[model.channels[0].topic]["t"][:n]}
    columns: dict[str, dict[int, np.ndarray]] = {}
    for ch in model.channels:
        cols = channels[ch.topic]
        for f in ch.fields:
            if f.col is None or f.col == -1:
                arrays[f.attr] = np.asarray(cols[f.key][:n], dtype=float)
            else:
                columns.setdefault(f.attr, {})[f.col] = cols[f.key][:n]
    for attr, by_col in columns.items():
        arrays[attr] = np.stack([by_col[i] for i in range(len(by_col))], axis=1).astype(float)
    return arrays


def result_from_channels(
    model: ModelSpec,
    scenario: nav.Scenario,
    status: str,
    detail: str,
    channels: Mapping[str, Mapping[str, np.ndarray]],
    metadata: Mapping[str, Mapping[str, str]] | None = None,
) -> Any:
    """Rebuild the result object of ``model`` from its channels (and the log's metadata)."""
    arrays = arrays_from_channels(model, channels)
    return model.build(scenario, status, detail, metadata or {}, **arrays)


def regenerated_summary(results: Mapping[str, Any]) -> dict[str, Any]:
    """The summary of a run rebuilt from its results, as the live run wrote it: one model's
    summary in its section (a kinematic run), or for a flight the kinematic, jsbsim and
    comparison sections (and the drifting twin's)."""
    if "kinematic" in results and "jsbsim" in results:
        from dnfsim.compare import closed_loop_summary

        return closed_loop_summary(
            results["kinematic"], results["jsbsim"], results.get("kinematic-drift")
        )
    if len(results) == 1:  # a kinematic run: its section, as every command writes it
        result = next(iter(results.values()))
        return {"scenario": result.scenario.name, result.model: result.summary()}
    return {name: result.summary() for name, result in results.items()}
