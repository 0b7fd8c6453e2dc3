"""Read a dnfsim MCAP log back: numpy columns per channel, and the run's results.

>>> from dnfsim.log.reader import load_channels, load_run
>>> cols = load_channels("out/run.mcap")            # {topic: {column: ndarray}}
>>> cols["/kinematic/state"]["phi1"]                # (N,) bank, rad
>>> cols["/kinematic/state"]["t"]                   # (N,) simulation time, s
>>> run = load_run("out/run.mcap")
>>> run.results["kinematic"]                        # nav.KinematicResult, bit-equal to the live one
>>> run.summary, run.complete

A file cut short (SIGKILL, full disk) has no footer: it is read record by record up to the
cut, and everything before the last complete chunk is returned (``complete=False``; a model
without an end record gets status ``incomplete``). Anything that is not a dnfsim log raises
:class:`LogError` with one line naming the file and the problem.
"""

from __future__ import annotations

import io
import struct
import tomllib
import zlib
from collections import defaultdict
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import orjson
import zstandard
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import CRCValidationError, StreamReader

import nav
from dnfsim.log import channels as ch

_MAGIC = b"\x89MCAP0\r\n"
_TRUNCATION_ERRORS = (
    McapError,
    CRCValidationError,
    struct.error,
    zstandard.ZstdError,
    UnicodeDecodeError,
    EOFError,
    OverflowError,  # a chunk whose length field is not written yet (a log being written)
)


class LogError(nav.InputError):
    """A file that cannot be read as a dnfsim log; ``str(err)`` is one line."""


@dataclass
class _Raw:
    """What a pass over the file found."""

    library: str = ""
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    schemas: dict[int, str] = field(default_factory=dict)
    topics: dict[int, tuple[str, int, str]] = field(default_factory=dict)  # id: topic, schema, enc
    payloads: dict[int, list[bytes]] = field(default_factory=lambda: defaultdict(list))
    log_times: dict[int, list[int]] = field(default_factory=lambda: defaultdict(list))
    complete: bool = False


def _add_record(raw: _Raw, record: Any) -> None:
    if isinstance(record, Message):
        raw.payloads[record.channel_id].append(record.data)
        raw.log_times[record.channel_id].append(record.log_time)
    elif isinstance(record, Channel):
        raw.topics[record.id] = (record.topic, record.schema_id, record.message_encoding)
    elif isinstance(record, Schema):
        raw.schemas[record.id] = record.name
    elif isinstance(record, Metadata):
        raw.metadata[record.name] = dict(record.metadata)
    elif isinstance(record, Header):
        raw.library = record.library
    elif isinstance(record, Footer):
        raw.complete = True


def _add_chunk(raw: _Raw, chunk: Chunk) -> None:
    """Parse the records of a chunk (messages with ``struct``: the hot loop)."""
    if chunk.compression == "zstd":
        buf = zstandard.ZstdDecompressor().decompress(
            chunk.data, max_output_size=chunk.uncompressed_size
        )
    elif chunk.compression == "":
        buf = chunk.data
    else:
        raise McapError(f"unsupported chunk compression {chunk.compression!r}")
    if chunk.uncompressed_crc and zlib.crc32(buf) != chunk.uncompressed_crc:
        raise McapError("chunk CRC mismatch")
    unpack = struct.unpack_from
    pos, n = 0, len(buf)
    payloads, log_times = raw.payloads, raw.log_times
    while pos < n:
        opcode, length = unpack("<BQ", buf, pos)
        start, pos = pos + 9, pos + 9 + length
        if opcode == Opcode.MESSAGE:
            (cid,) = unpack("<H", buf, start)
            (log_time,) = unpack("<Q", buf, start + 6)
            payloads[cid].append(buf[start + 22 : pos])
            log_times[cid].append(log_time)
        elif opcode == Opcode.CHANNEL:
            _add_record(raw, Channel.read(ReadDataStream(io.BytesIO(buf[start:pos]))))
        elif opcode == Opcode.SCHEMA:
            _add_record(raw, Schema.read(ReadDataStream(io.BytesIO(buf[start:pos]))))


def _read(path: Path) -> _Raw:
    """All records of the file up to its end or to the first damaged record."""
    try:
        data = path.read_bytes()
    except OSError as err:
        raise LogError(f"{path}: cannot read: {err.strerror}") from None
    if not data:
        raise LogError(f"{path}: empty file, not an MCAP log")
    if not data.startswith(_MAGIC[: len(data)]) or len(data) < len(_MAGIC):
        raise LogError(f"{path}: not an MCAP file (no MCAP magic bytes at the start)")
    raw = _Raw()
    reader = StreamReader(io.BytesIO(data), emit_chunks=True, record_size_limit=len(data))
    try:
        for record in reader.records:
            if isinstance(record, Chunk):
                _add_chunk(raw, record)
            else:
                _add_record(raw, record)
    except _TRUNCATION_ERRORS:
        raw.complete = False
    return raw


def _check_dnfsim(path: Path, raw: _Raw) -> int:
    """The run's start time (ns); raises LogError if the file is not a dnfsim log."""
    run = raw.metadata.get("dnfsim.run")
    if run is None:
        if not raw.complete:
            raise LogError(f"{path}: truncated MCAP file with no dnfsim metadata")
        library = raw.library or "an unknown writer"
        raise LogError(f"{path}: not a dnfsim log (no dnfsim.run metadata; written by {library})")
    try:
        return int(run["start_time_ns"])
    except (KeyError, ValueError):
        raise LogError(f"{path}: dnfsim.run metadata has no valid start_time_ns") from None


def _flatten(msg: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in msg.items():
        if isinstance(value, dict):
            out |= _flatten(value, f"{prefix}{key}.")
        else:
            out[f"{prefix}{key}"] = value
    return out


def _array(values: list[Any]) -> np.ndarray:
    """One column: float (null -> NaN), int, bool or str arrays; object when ragged/mixed."""
    first = values[0]
    try:
        if isinstance(first, bool):
            return np.array(values, dtype=bool)
        if isinstance(first, int):
            return np.array(values, dtype=np.int64)
        if isinstance(first, str):
            return np.array(values, dtype=str)
        if first is None or isinstance(first, float | list):
            return np.array(values, dtype=float)
    except (ValueError, TypeError):
        pass
    out = np.empty(len(values), dtype=object)
    out[:] = values
    return out


def _columns(payloads: list[bytes], log_times: list[int], start_ns: int) -> dict[str, np.ndarray]:
    if not payloads:
        return {"t": np.empty(0)}
    msgs = orjson.loads(b"[" + b",".join(payloads) + b"]")
    if any(isinstance(v, dict) for v in msgs[0].values()):
        msgs = [_flatten(m) for m in msgs]
    cols: dict[str, np.ndarray] = {}
    if "t" in msgs[0]:
        cols["t"] = np.array([m["t"] for m in msgs], dtype=float)
    else:
        cols["t"] = (np.array(log_times, dtype=np.int64) - start_ns) / 1e9
    for key in msgs[0]:
        if key != "t":
            cols[key] = _array([m.get(key) for m in msgs])
    return cols


def _channels(raw: _Raw, start_ns: int) -> dict[str, dict[str, np.ndarray]]:
    out = {}
    for cid, (topic, _, encoding) in raw.topics.items():
        if encoding == "json":
            out[topic] = _columns(raw.payloads.get(cid, []), raw.log_times.get(cid, []), start_ns)
    return out


def load_channels(path: str | Path) -> dict[str, dict[str, np.ndarray]]:
    """Load every JSON channel of a dnfsim log into numpy arrays.

    Parameters
    ----------
    path : a ``run.mcap`` written by dnfsim (a file cut short is read up to the cut).

    Returns
    -------
    ``{topic: {column: array}}``: one array per message field, in message order. Every topic
    has ``t``, the simulation time in s (the message's own ``t``, else its log time minus the
    run's start). Nested fields are flattened with dots (``translation.x``); numbers become
    float arrays (JSON null -> NaN), fixed-length number lists 2-D float arrays, strings str
    arrays, anything else (e.g. scene entities) object arrays.

    Raises
    ------
    LogError : not a readable dnfsim log.
    """
    path = Path(path)
    raw = _read(path)
    return _channels(raw, _check_dnfsim(path, raw))


@dataclass(frozen=True)
class LoadedRun:
    """A dnfsim log read back (:func:`load_run`).

    Attributes
    ----------
    path : the file.
    metadata : the MCAP metadata records, ``{name: {key: str}}`` (``dnfsim.run``,
        ``dnfsim.scenario``, ``dnfsim.parameters``, ``dnfsim.versions``, ...).
    scenario : the scenario, rebuilt from the stored scenario text.
    channels : :func:`load_channels` of the file.
    schemas : ``{topic: schema name}``.
    results : ``{model: result}`` (e.g. ``"kinematic"``: :class:`nav.KinematicResult`) for
        every model with at least one sample.
    summary : the final summary record; for a file without one, regenerated from
        ``results`` (``None`` when there is no sample at all).
    complete : False when the file was cut short (no footer).
    start_time_ns : the run's wall-clock start, ns since the Unix epoch.
    """

    path: Path
    metadata: dict[str, dict[str, str]]
    scenario: nav.Scenario
    channels: dict[str, dict[str, np.ndarray]]
    schemas: dict[str, str]
    results: dict[str, Any]
    summary: dict[str, Any] | None
    complete: bool
    start_time_ns: int

    @property
    def aircraft_profile(self) -> str | None:
        """The aircraft profile text stored by a JSBSim run."""
        return self.metadata.get("dnfsim.aircraft", {}).get("text")

    @property
    def parameters(self) -> dict[str, Any]:
        """The ``dnfsim.parameters`` record with its JSON values decoded."""
        return {k: orjson.loads(v) for k, v in self.metadata.get("dnfsim.parameters", {}).items()}


def _scenario(path: Path, metadata: dict[str, dict[str, str]]) -> nav.Scenario:
    record = metadata.get("dnfsim.scenario")
    if record is None or "text" not in record:
        raise LogError(f"{path}: no dnfsim.scenario metadata (scenario text)")
    try:
        data = tomllib.loads(record["text"])
        return nav.scenario_from_dict(data, record.get("source", "<log>"), record["text"])
    except tomllib.TOMLDecodeError as err:
        raise LogError(f"{path}: stored scenario text is malformed TOML: {err}") from None
    except nav.InputError as err:
        raise LogError(f"{path}: stored scenario: {err}") from None


def load_run(path: str | Path) -> LoadedRun:
    """Read a dnfsim log: metadata, scenario, channels, rebuilt results and summary.

    Raises
    ------
    LogError : not a readable dnfsim log (one line naming the file and the problem).
    """
    path = Path(path)
    raw = _read(path)
    start_ns = _check_dnfsim(path, raw)
    scenario = _scenario(path, raw.metadata)
    channels = _channels(raw, start_ns)
    results = {}
    for name, spec in ch.MODELS.items():
        if not all(topic in channels for topic in spec.topics):
            continue
        if min(len(channels[topic]["t"]) for topic in spec.topics) == 0:
            continue
        end = raw.metadata.get(f"dnfsim.end.{name}")
        if end is not None:
            status, detail = end["status"], end["detail"]
        else:
            t_last = channels[spec.topics[0]]["t"][-1]
            status, detail = "incomplete", f"log ends at t = {t_last:.3f} s (no end record)"
        results[name] = ch.result_from_channels(
            spec, scenario, status, detail, channels, raw.metadata
        )
    if "dnfsim.summary" in raw.metadata:
        summary = orjson.loads(raw.metadata["dnfsim.summary"]["json"])
    else:
        summary = ch.regenerated_summary(results) if results else None
    return LoadedRun(
        path=path,
        metadata=raw.metadata,
        scenario=scenario,
        channels=channels,
        schemas={topic: raw.schemas.get(sid, "") for topic, sid, _ in raw.topics.values()},
        results=results,
        summary=summary,
        complete=raw.complete,
        start_time_ns=start_ns,
    )
