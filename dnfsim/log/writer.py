"""Write one run as an MCAP file (``run.mcap``): channels, Foxglove scene, metadata, summary.

Usage (kinematic)::

    with RunLog(out / "run.mcap", scenario, parameters={"command": "kinematic"}) as log:
        result = nav.simulate(scenario, observer=log.kinematic_observer())
        log.end("kinematic", result.status, result.detail)
        log.finish(result.summary())

A model that is not run by ``nav.simulate`` streams its samples itself:
``stream = log.stream("flight", metres_per_unit=36.0)``, then ``stream.sample(t, row)`` with
a sample row (see :mod:`dnfsim.log.channels`).

File layout
-----------
* zstd chunks; message log times are ``start_time_ns + round(t * 1e9)`` with ``start_time_ns``
  the wall-clock start of the run (ns since the Unix epoch), ``t`` the simulation time.
* Metadata records: ``dnfsim.run`` (format, start time, decimation, seed, ...),
  ``dnfsim.scenario`` (the scenario file's text and source), ``dnfsim.aircraft`` (the aircraft
  profile's text, when given), ``dnfsim.parameters`` (every parameter, JSON values),
  ``dnfsim.versions``; per model ``dnfsim.end.<model>`` (status, detail); last
  ``dnfsim.summary`` (``{"json": <summary>}``).
* Foxglove topics: ``/scene`` (``foxglove.SceneUpdate``: workspace, obstacles, start, target,
  vehicles, paths in one segment per flush), ``/tf`` (``foxglove.FrameTransform``),
  ``/events`` (``foxglove.Log``) and ``/<model>/location`` (``foxglove.LocationFix``) for a
  model with geodetic position.

Crash safety: the open chunk is closed and the file flushed at the first sample and then
every ``flush_period_s`` of simulated time, so a SIGKILL loses at most that much (a flight
hands its samples over once per simulated second: up to a second more); the reader
recovers everything before the cut (:func:`dnfsim.log.reader.load_run`). On Ctrl-C, call
:meth:`RunLog.close` with ``status="interrupted"`` (leaving the ``with`` block on an exception
does that too): the summary is regenerated from the logged samples and the file is finished.
While a log is open in the main thread (and SIGINT has Python's default handler), Ctrl-C is
deferred until the record being written is complete, so it never leaves a half record.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import math
import platform
import signal
import struct
import subprocess
import threading
import time
from collections.abc import Iterable, Iterator, Mapping
from importlib import metadata as _importlib_metadata
from itertools import chain
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
import orjson
import tomli_w
from mcap.opcode import Opcode
from mcap.records import MessageIndex
from mcap.writer import CompressionType, Writer

import dnfsim
import nav
from dnfsim.log import channels as ch
from dnfsim.log import foxglove as fx
from nav.simulate import Observer

FORMAT_VERSION = "1"
# Chunks are closed by the flush timer, not by size (a sample never straddles two chunks
# unless one flush period holds more than this).
_CHUNK_BYTES = 64 * 1024 * 1024
_JSON_OPTS = orjson.OPT_SERIALIZE_NUMPY | orjson.OPT_NON_STR_KEYS


_MESSAGE_HEADER = struct.Struct("<BQHIQQ")  # opcode, record length, channel, sequence, times
_MESSAGE_OPCODE = 0x05


class _MessageIndex(MessageIndex):
    """:class:`mcap.records.MessageIndex` written with one ``struct.pack`` (the stock one
    writes every (time, offset) entry field by field); same bytes."""

    def write(self, stream) -> None:
        stream.start_record(Opcode.MESSAGE_INDEX)
        stream.write2(self.channel_id)
        stream.write4(len(self.records) * 16)
        stream.write(struct.pack(f"<{2 * len(self.records)}Q", *chain.from_iterable(self.records)))
        stream.finish_record()


class FastWriter(Writer):
    """:class:`mcap.writer.Writer` with a lean :meth:`add_message` and message indexes packed
    at once (a sample writes several messages, and the stock path costs about 3 us each).
    The bytes written are identical to the stock writer's (tested); it relies on the
    writer's private chunk builder and statistics.
    """

    def add_message(
        self, channel_id: int, log_time: int, data: bytes, publish_time: int, sequence: int = 0
    ) -> None:
        stats = self._Writer__statistics
        if stats.message_count == 0 or log_time < stats.message_start_time:
            stats.message_start_time = log_time
        if log_time > stats.message_end_time:
            stats.message_end_time = log_time
        stats.channel_message_counts[channel_id] += 1
        stats.message_count += 1
        chunk = self._Writer__chunk_builder
        if chunk.num_messages == 0 or log_time < chunk.message_start_time:
            chunk.message_start_time = log_time
        if log_time > chunk.message_end_time:
            chunk.message_end_time = log_time
        index = chunk.message_indices.get(channel_id)
        if index is None:
            index = chunk.message_indices[channel_id] = _MessageIndex(channel_id, [])
        records = chunk.record_writer
        index.records.append((log_time, records.count))
        chunk.num_messages += 1
        records.write(
            _MESSAGE_HEADER.pack(
                _MESSAGE_OPCODE, 22 + len(data), channel_id, sequence, log_time, publish_time
            )
        )
        records.write(data)
        self._Writer__maybe_finalize_chunk()


def _json(obj: Any) -> bytes:
    return orjson.dumps(obj, option=_JSON_OPTS)


def versions() -> dict[str, str]:
    """Versions of dnfsim, Python and the libraries a run depends on (git revision if any)."""
    out = {"dnfsim": dnfsim.__version__, "python": platform.python_version()}
    for package in ("numpy", "jsbsim", "mcap", "orjson"):
        try:
            out[package] = _importlib_metadata.version(package)
        except _importlib_metadata.PackageNotFoundError:
            continue
    try:
        rev = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=Path(__file__).resolve().parent,
            capture_output=True,
            text=True,
            timeout=5,
            check=True,
        ).stdout.strip()
        out["git_revision"] = rev
    except (OSError, subprocess.SubprocessError):
        pass
    return out


class ModelStream:
    """The samples of one model going into a :class:`RunLog` (made by :meth:`RunLog.stream`)."""

    def __init__(self, log: RunLog, spec: ch.ModelSpec, position_scale: float):
        self._log = log
        self.spec = spec
        self._scale = position_scale
        self._ids = [log.channel(c.topic, c.schema_name, c.schema_bytes()) for c in spec.channels]
        self._tf = log.channel("/tf", fx.FRAME_TRANSFORM, fx.schema_bytes(fx.FRAME_TRANSFORM))
        self._fix = (
            log.channel(f"/{spec.name}/location", fx.LOCATION_FIX, fx.schema_bytes(fx.LOCATION_FIX))
            if spec.pose.geodetic
            else None
        )
        self._count = 0
        self._pending: tuple[float, Mapping[str, Any]] | None = None
        self._next_flush: float | None = None
        self._path: list[tuple[float, float, float]] = []
        self._segments = 0
        self.last_t: float | None = None
        self.ended = False
        radius = log.scenario.workspace.vehicle_radius or 0.01 * log.scenario.workspace.radius
        log.scene([fx.vehicle_entity(log.start_time_ns, spec.body_frame, radius, spec.color)])

    def sample(self, t: float, row: Mapping[str, Any]) -> None:
        """Log one sample (every ``decimation``-th one; the last one is kept by :meth:`end`)."""
        with self._log.atomic():
            self._sample(t, row)

    def samples(self, rows: Iterable[tuple[float, Mapping[str, Any]]]) -> None:
        """:meth:`sample` for each ``(t, row)``, Ctrl-C deferred once for all of them."""
        with self._log.atomic():
            for t, row in rows:
                self._sample(t, row)

    def _sample(self, t: float, row: Mapping[str, Any]) -> None:
        i = self._count
        self._count += 1
        if i % self._log.decimation:
            self._pending = (t, row)
            return
        self._pending = None
        self._write_records(t, row)

    def _write(self, t: float, row: Mapping[str, Any]) -> None:
        with self._log.atomic():
            self._write_records(t, row)

    def _write_records(self, t: float, row: Mapping[str, Any]) -> None:
        log, spec = self._log, self.spec
        ns = log.start_time_ns + round(t * 1e9)
        add = log.writer.add_message
        for cid, (_, data) in zip(self._ids, ch.messages_for_sample(spec, t, row), strict=True):
            add(cid, ns, data, ns)
        (p_attr, p_col), (a_attr, a_col) = spec.pose.position, spec.pose.attitude
        pos = row[p_attr]
        s = self._scale
        point = (pos[p_col] * s, pos[p_col + 1] * s, pos[p_col + 2] * s)
        att = row[a_attr]
        q = fx.quaternion_from_euler(att[a_col], att[a_col + 1], att[a_col + 2])
        tf = fx.frame_transform(ns, fx.NED_FRAME, spec.body_frame, point, q)
        add(self._tf, ns, _json(tf), ns)
        if self._fix is not None and spec.pose.geodetic is not None:
            g_attr, g_col = spec.pose.geodetic
            g = row[g_attr]
            lat, lon = math.degrees(g[g_col]), math.degrees(g[g_col + 1])
            fix = fx.location_fix(ns, spec.body_frame, lat, lon, g[g_col + 2])
            add(self._fix, ns, _json(fix), ns)
        self._path.append(point)
        self.last_t = t
        if self._next_flush is None or t >= self._next_flush:
            self._flush(t)

    def _flush(self, t: float) -> None:
        log = self._log
        ns = log.start_time_ns + round(t * 1e9)
        if len(self._path) >= 2:
            line = fx.line_strip(self._path, self.spec.color[:3] + (0.9,), 2.0)
            name = f"{self.spec.name}/path/{self._segments}"
            log.scene([fx.entity(ns, fx.NED_FRAME, name, lines=[line])], ns)
            self._segments += 1
            self._path = self._path[-1:]
        log.static_transform(ns)
        log.writer.flush()
        self._next_flush = t + log.flush_period_s - 1e-9

    def end(self, status: str, detail: str) -> None:
        """Write the held last sample, the path, an event and the ``dnfsim.end`` record."""
        with self._log.atomic():
            self._end(status, detail)

    def _end(self, status: str, detail: str) -> None:
        if self.ended:
            return
        if self._pending is not None:
            self._write(*self._pending)
            self._pending = None
        t = self.last_t if self.last_t is not None else 0.0
        level = "info" if status in ("arrived", "captured") else "warning"
        self._log.event(t, level, f"{self.spec.name}: {status} ({detail})")
        self._log.writer.add_metadata(
            f"dnfsim.end.{self.spec.name}",
            {"status": status, "detail": detail, "samples": str(self._count)},
        )
        self._flush(t)
        self.ended = True


class LogBase:
    """What both log writers share: Ctrl-C is deferred while a record is being written (so
    it never leaves half a record), and leaving a ``with`` block closes the file with the
    status ``incomplete`` (no finish), ``interrupted`` (Ctrl-C) or ``error``."""

    _busy = False
    _sigint_pending = False
    _previous_sigint: Any = None

    def _defer_ctrl_c(self) -> None:
        """Take over SIGINT (main thread, Python's default handler only)."""
        if (
            threading.current_thread() is threading.main_thread()
            and signal.getsignal(signal.SIGINT) is signal.default_int_handler
        ):
            self._previous_sigint = signal.signal(signal.SIGINT, self._on_sigint)

    def _restore_ctrl_c(self) -> None:
        if self._previous_sigint is not None:
            signal.signal(signal.SIGINT, self._previous_sigint)
            self._previous_sigint = None

    def _on_sigint(self, signum: int, frame: Any) -> None:
        """Raise KeyboardInterrupt now, or after the record being written (never inside)."""
        if self._busy:
            self._sigint_pending = True
        else:
            raise KeyboardInterrupt

    @contextlib.contextmanager
    def atomic(self) -> Iterator[None]:
        """Defer Ctrl-C until the records written inside are complete."""
        if self._busy:
            yield
            return
        self._busy = True
        try:
            yield
        finally:
            self._busy = False
        if self._sigint_pending:
            self._sigint_pending = False
            raise KeyboardInterrupt

    def close(self, status: str = "interrupted") -> dict[str, Any] | None:
        raise NotImplementedError

    def __enter__(self):
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc_type is None:
            self.close("incomplete")
        elif issubclass(exc_type, KeyboardInterrupt):
            self.close("interrupted")
        else:
            self.close("error")


class RunLog(LogBase):
    """One MCAP log of one run (a context manager).

    Parameters
    ----------
    path : the file to write (``DIR/run.mcap``); overwritten.
    scenario : the scenario run (its file text is stored; the scene is drawn from it).
    parameters : every other parameter of the run (CLI options, model name, ...); JSON values.
    aircraft_profile : the aircraft profile's text, for JSBSim runs.
    seed : the run's seed (default: the scenario's).
    start_time_ns : wall-clock start, ns since the Unix epoch (default: now). Must be > 0.
    decimation : log every N-th sample (and always the last one).
    flush_period_s : simulated seconds between two flushes (crash safety).
    """

    def __init__(
        self,
        path: str | Path,
        scenario: nav.Scenario,
        *,
        parameters: Mapping[str, Any] | None = None,
        aircraft_profile: str | None = None,
        seed: int | None = None,
        start_time_ns: int | None = None,
        decimation: int = 1,
        flush_period_s: float = 1.0,
    ):
        if decimation < 1:
            raise ValueError(f"decimation must be >= 1, got {decimation}")
        if not flush_period_s > 0:
            raise ValueError(f"flush_period_s must be > 0, got {flush_period_s}")
        self.path = Path(path)
        self.scenario = scenario
        self.start_time_ns = time.time_ns() if start_time_ns is None else int(start_time_ns)
        if self.start_time_ns <= 0:
            raise ValueError("start_time_ns must be > 0 (a zero start time trips MCAP readers)")
        self.decimation = decimation
        self.flush_period_s = flush_period_s
        self._file = self.path.open("wb")
        self.writer = FastWriter(
            self._file, chunk_size=_CHUNK_BYTES, compression=CompressionType.ZSTD
        )
        self.writer.start(profile="", library=f"dnfsim/{dnfsim.__version__}")
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._streams: dict[str, ModelStream] = {}
        self.closed = False
        self._defer_ctrl_c()
        seed = scenario.seed if seed is None else seed
        self._write_metadata(parameters or {}, aircraft_profile, seed)
        self.scene(fx.workspace_entities(self.start_time_ns, scenario))
        self.static_transform(self.start_time_ns)
        self.writer.flush()

    # --- records ---------------------------------------------------------------------

    def _write_metadata(self, parameters: Mapping[str, Any], aircraft: str | None, seed: Any):
        s = self.scenario
        start = _dt.datetime.fromtimestamp(self.start_time_ns / 1e9, _dt.UTC)
        self.writer.add_metadata(
            "dnfsim.run",
            {
                "format": FORMAT_VERSION,
                "start_time_ns": str(self.start_time_ns),
                "start_time_utc": start.isoformat(),
                "decimation": str(self.decimation),
                "flush_period_s": repr(self.flush_period_s),
                "seed": "" if seed is None else str(seed),
            },
        )
        text = s.text or tomli_w.dumps(s.to_dict())
        self.writer.add_metadata("dnfsim.scenario", {"text": text, "source": s.source})
        if aircraft is not None:
            self.writer.add_metadata("dnfsim.aircraft", {"text": aircraft})
        params = {f"scenario.{k}": _json(v).decode() for k, v in s.to_dict().items()}
        params["scenario.control.k_u_resolved"] = repr(s.control.k_u)
        params |= {str(k): _json(v).decode() for k, v in parameters.items()}
        self.writer.add_metadata("dnfsim.parameters", params)
        self.writer.add_metadata("dnfsim.versions", versions())

    def channel(self, topic: str, schema_name: str, schema: bytes) -> int:
        """The id of ``topic`` (JSON messages, ``jsonschema`` schema), registered on first use."""
        cid = self._channels.get(topic)
        if cid is None:
            sid = self._schemas.get(schema_name)
            if sid is None:
                sid = self.writer.register_schema(schema_name, "jsonschema", schema)
                self._schemas[schema_name] = sid
            cid = self.writer.register_channel(topic, "json", sid)
            self._channels[topic] = cid
        return cid

    def _publish(self, topic: str, schema_name: str, ns: int, msg: dict[str, Any]) -> None:
        with self.atomic():
            cid = self.channel(topic, schema_name, fx.schema_bytes(schema_name))
            self.writer.add_message(cid, ns, _json(msg), ns)

    def scene(self, entities: list[dict[str, Any]], ns: int | None = None) -> None:
        """Publish a ``foxglove.SceneUpdate`` on ``/scene``."""
        ns = self.start_time_ns if ns is None else ns
        self._publish("/scene", fx.SCENE_UPDATE, ns, fx.scene_update(entities))

    def static_transform(self, ns: int) -> None:
        """Publish world -> ned on ``/tf`` (repeated at every flush, so seeking finds it)."""
        self._publish("/tf", fx.FRAME_TRANSFORM, ns, fx.world_from_ned(ns))

    def event(self, t: float, level: str, message: str) -> None:
        """Publish a ``foxglove.Log`` on ``/events`` at simulation time ``t`` (s).

        ``level`` is ``debug``, ``info``, ``warning``, ``error`` or ``fatal``.
        """
        ns = self.start_time_ns + round(t * 1e9)
        self._publish("/events", fx.LOG, ns, fx.log(ns, level, message))

    # --- models ----------------------------------------------------------------------

    def stream(self, model: str, *, metres_per_unit: float = 1.0) -> ModelStream:
        """The sample stream of ``model`` (a key of :data:`dnfsim.log.channels.MODELS`).

        ``metres_per_unit`` scales a model whose position is in metres into the scene's units.
        """
        if model not in self._streams:
            spec = ch.MODELS[model]
            scale = 1.0 if spec.pose.in_units else 1.0 / metres_per_unit
            self._streams[model] = ModelStream(self, spec, scale)
        return self._streams[model]

    def kinematic_observer(self) -> Observer:
        """An observer for ``nav.simulate(scenario, observer=...)`` that logs every sample."""
        sample = self.stream("kinematic").sample
        row = ch.kinematic_row

        def observe(
            t: float,
            n: tuple[float, ...],
            cmd: nav.Command,
            clear_obs: tuple[float, ...],
            clear_bound: float,
        ) -> None:
            sample(t, row(n, cmd, clear_obs, clear_bound))

        return observe

    def flight_observer(self, metres_per_unit: float):
        """An observer for ``fdm_bridge.flight.fly(..., observer=...)`` logging every sample
        of each block it receives, with ``/events`` for the trimmed start and each
        translation switching on or off. The clearances are computed here, against the
        log's scenario: fly that one."""
        from fdm_bridge.flight import P_NED, clearances, flight_row
        from fdm_bridge.flight_result import FLIGHT_FLAGS as FLAGS

        samples = self.stream("jsbsim", metres_per_unit=metres_per_unit).samples
        state: dict[str, Any] = {}  # the last position and flags of the previous block

        def observe(block: np.ndarray) -> None:
            p_ned_m = block[:, P_NED]
            clear_obs, clear_bound = clearances(
                self.scenario, metres_per_unit, p_ned_m, state.get("p_ned_m")
            )
            state["p_ned_m"] = p_ned_m[-1:]
            samples(rows(block.tolist(), clear_obs.tolist(), clear_bound.tolist()))

        def rows(block: list, clear_obs: list, clear_bound: list):
            for sample, obs, bound in zip(block, clear_obs, clear_bound, strict=True):
                t, row = sample[0], flight_row(sample, obs, bound)
                if "flags" not in state:
                    self.event(t, "info", (
                        f"jsbsim: trimmed start, h = {row['geodetic'][2]:.0f} m, true "
                        f"airspeed {row['airspeed_mps'][0]:.1f} m/s, course "
                        f"{math.degrees(row['course_rad']):.1f} deg, gamma "
                        f"{math.degrees(row['gamma_rad']):.1f} deg"
                    ))  # fmt: skip
                    state["flags"] = [0.0] * len(FLAGS)
                for name, was, now in zip(FLAGS, state["flags"], row["flags"], strict=True):
                    if bool(now) != bool(was):
                        self.event(t, "info", f"jsbsim: {name} {'on' if now else 'off'}")
                state["flags"] = row["flags"]
                yield t, row

        return observe

    def end(self, model: str, status: str, detail: str) -> None:
        """Record how ``model``'s run ended (writes its last held sample)."""
        self.stream(model).end(status, detail)

    # --- closing ---------------------------------------------------------------------

    def finish(self, summary: Mapping[str, Any]) -> None:
        """Write the summary record and finish the file (streams not ended end with the
        summary's status)."""
        if self.closed:
            return
        with self.atomic():
            for stream in self._streams.values():
                stream.end(str(summary.get("status", "unknown")), str(summary.get("detail", "")))
            self.writer.add_metadata("dnfsim.summary", {"json": _json(summary).decode()})
            self.writer.finish()
            self._file.close()
            self.closed = True
            self._restore_ctrl_c()

    def close(self, status: str = "interrupted") -> dict[str, Any] | None:
        """Finish a run that did not reach :meth:`finish` (e.g. Ctrl-C).

        Every open stream ends with ``status``; the summary is regenerated from the logged
        samples (the same way :func:`dnfsim.log.reader.load_run` recovers a cut file) and
        written; the file is finished. Returns that summary (``None`` if already closed).
        """
        if self.closed:
            return None
        from dnfsim.log import reader as logreader

        with self.atomic():
            for stream in self._streams.values():
                t = stream.last_t if stream.last_t is not None else 0.0
                stream.end(status, f"{status} at t = {t:.3f} s")
            self.writer.flush()
            results = logreader.load_run(self.path).results
            summary = (
                ch.regenerated_summary(results)
                if results
                else {"status": status, "detail": "no samples logged"}
            )
            self.finish(summary)
        return summary
