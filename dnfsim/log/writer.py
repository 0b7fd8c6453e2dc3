"""Write one run as an MCAP file (``run.mcap``) with the Foxglove SDK: channels, scene,
metadata, summary.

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
* Written by foxglove-sdk (``foxglove.open_mcap`` on a ``foxglove.Context`` of its own):
  every channel has message encoding ``json`` and a JSON Schema (schema encoding
  ``jsonschema``), Foxglove's well-known types included; the JSON bytes go into the file as
  they were encoded (orjson). Chunks: :data:`COMPRESSION` (zstd level 1, chosen by
  ``benchmarks/bench_mcap.py``). Message log times (= publish times) are
  ``start_time_ns + round(t * 1e9)`` with ``start_time_ns`` the wall-clock start of the run
  (ns since the Unix epoch), ``t`` the simulation time.
* Metadata records: first those of :mod:`dnfsim.log.metadata` (``dnfsim.run``,
  ``dnfsim.scenario``, ``dnfsim.aircraft``, ``dnfsim.parameters``, ``dnfsim.versions``);
  per model ``dnfsim.end.<model>`` (status, detail); last ``dnfsim.summary``
  (``{"json": <summary>}``).
* Foxglove topics: ``/scene`` (``foxglove.SceneUpdate``: workspace, obstacles, start, target,
  vehicles, paths in one segment per flush; a *twin*, the kinematic model beside a flight,
  is a translucent ghost), ``/tf`` (``foxglove.FrameTransform``), ``/events``
  (``foxglove.Log``) and ``/<model>/location`` (``foxglove.LocationFix``) for a model with
  geodetic position; each model's samples are written by its
  :class:`~dnfsim.log.stream.ModelStream`.

Crash safety: the open chunk is closed and the file flushed at the first sample and then
every ``flush_period_s`` of simulated time, so a SIGKILL loses at most that much (a flight
hands its samples over once per simulated second: up to a second more); the reader
recovers everything before the cut (:func:`dnfsim.log.reader.load_run`). On Ctrl-C, call
:meth:`RunLog.close` with ``status="interrupted"`` (leaving the ``with`` block on an exception
does that too): the summary is regenerated from the logged samples and the file is finished.
While a log is open in the main thread (and SIGINT has Python's default handler), Ctrl-C is
deferred until the record being written is complete, so it never leaves a half record.

Live view: with ``live=LiveOptions(...)`` a Foxglove WebSocket server on the same context
receives every message too (:mod:`dnfsim.log.live`; the pacing is the writer process's,
:mod:`dnfsim.log.proc`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import foxglove
import numpy as np
from foxglove.mcap import MCAPCompression, MCAPWriteOptions

import nav
from dnfsim.log import channels as ch
from dnfsim.log import foxglove as fx
from dnfsim.log import live as lv
from dnfsim.log.base import LogBase, default_twins
from dnfsim.log.metadata import start_records
from dnfsim.log.stream import TF_CHANNEL, ChannelArgs, ModelStream, json_bytes, model_channels
from nav.simulate import Observer

_CODECS = {"zstd": MCAPCompression.Zstd, "lz4": MCAPCompression.Lz4, "none": None}


@dataclass(frozen=True)
class Compression:
    """How a log's chunks are compressed.

    Attributes
    ----------
    codec : ``"zstd"``, ``"lz4"`` or ``"none"`` (:func:`dnfsim.log.reader.load_run` reads
        zstd and uncompressed chunks).
    level : the zstd level (0: the library's default, 3).
    chunk_bytes : the uncompressed size at which a chunk is closed; the flush timer closes
        chunks earlier (a simulated second of a flight is about 40 kB).
    """

    codec: str = "zstd"
    level: int = 1
    chunk_bytes: int = 1 << 20

    def __post_init__(self) -> None:
        if self.codec not in _CODECS:
            raise ValueError(f"codec must be one of {sorted(_CODECS)}, got {self.codec!r}")

    def writer_options(self) -> MCAPWriteOptions:
        """The SDK's writer options (single-threaded compression, in the writer's thread)."""
        return MCAPWriteOptions(
            compression=_CODECS[self.codec],
            compression_level=self.level,
            compression_threads=0,
            chunk_size=self.chunk_bytes,
            profile="",
        )


COMPRESSION = Compression()
"""The compression of every log: zstd level 1, chunks closed by the flush timer. Chosen with
``benchmarks/bench_mcap.py`` (its docstring has the figures): on chunks of a simulated
second level 1 writes as fast as the default level 3 and 5 % smaller, the only zstd level
that keeps a flight's log under 0.9 MB per simulated minute without costing 2-3x the time;
lz4 is faster but 1.7x the size, no compression 3.5x."""


def log_channels(models: Iterable[str]) -> list[ChannelArgs]:
    """The channels a run of ``models`` writes: ``/scene``, ``/tf``, ``/events`` and each
    model's (:func:`dnfsim.log.stream.model_channels`), without repeats.

    :class:`RunLog` makes them before its live server starts. A channel made while a client
    is connected is advertised to it by foxglove-sdk (0.30) before the server records the
    channel as advertised to that client: a client that subscribes at once (as Foxglove
    does) can be refused ("attempted to subscribe to unknown channel") and never get the
    channel's messages; a live test saw it once in about ten runs."""
    scene = ("/scene", fx.SCENE_UPDATE, fx.schema_bytes(fx.SCENE_UPDATE))
    events = ("/events", fx.LOG, fx.schema_bytes(fx.LOG))
    channels: dict[str, ChannelArgs] = {}
    for args in [
        scene,
        TF_CHANNEL,
        events,
        *(c for m in models for c in model_channels(ch.MODELS[m])),
    ]:
        channels.setdefault(args[0], args)
    return list(channels.values())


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
    compression : the chunks' compression (default :data:`COMPRESSION`).
    twins : models simulated ahead beside the run's own (drawn as ghosts; a live view
        streams them on the run's clock); default :func:`~dnfsim.log.base.default_twins`.
    models : the models the run will log (keys of :data:`dnfsim.log.channels.MODELS`):
        their channels are made at the start, with ``/scene``, ``/tf`` and ``/events``
        (:func:`log_channels`), so that a live view advertises all of them when a client
        connects; a model not named gets its channels when its first sample comes.
    live : also serve every message to Foxglove over WebSocket
        (:func:`dnfsim.log.live.start_server`; :attr:`server`). Raises
        :class:`~dnfsim.log.live.LiveError` if the server cannot listen.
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
        compression: Compression = COMPRESSION,
        twins: Iterable[str] | None = None,
        models: Iterable[str] = (),
        live: lv.LiveOptions | None = None,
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
        self.twins = tuple(default_twins(aircraft_profile) if twins is None else twins)
        self.latest_ns = self.start_time_ns  # the latest log time written
        self._context = foxglove.Context()  # one per file: its channels go to this file only
        self._channels: dict[str, foxglove.Channel] = {}
        for args in log_channels(models):
            self.channel(*args)
        self.server, self.subscriptions = (
            lv.start_server(self._context, live) if live is not None else (None, None)
        )
        try:
            self.writer = foxglove.open_mcap(
                self.path,
                allow_overwrite=True,
                context=self._context,
                writer_options=compression.writer_options(),
            )
        except BaseException:
            self.stop_server()
            raise
        self._streams: dict[str, ModelStream] = {}
        self._events: list[bytes] | None = [] if self.server is not None else None
        self.closed = False
        self._defer_ctrl_c()
        seed = scenario.seed if seed is None else seed
        self._write_metadata(parameters or {}, aircraft_profile, seed)
        self.scene(fx.workspace_entities(self.start_time_ns, scenario))
        self.static_transform(self.start_time_ns)
        self.writer.flush()

    # --- records ---------------------------------------------------------------------

    def _write_metadata(self, parameters: Mapping[str, Any], aircraft: str | None, seed: Any):
        records = start_records(
            self.scenario,
            parameters,
            aircraft,
            seed,
            start_time_ns=self.start_time_ns,
            decimation=self.decimation,
            flush_period_s=self.flush_period_s,
        )
        for name, record in records:
            self.writer.write_metadata(name, record)

    def channel(self, topic: str, schema_name: str, schema: bytes) -> foxglove.Channel:
        """The channel of ``topic`` (JSON messages, ``jsonschema`` schema), made on first use."""
        channel = self._channels.get(topic)
        if channel is None:
            channel = foxglove.Channel(
                topic,
                message_encoding="json",
                schema=foxglove.Schema(name=schema_name, encoding="jsonschema", data=schema),
                context=self._context,
            )
            self._channels[topic] = channel
        return channel

    def _publish(self, topic: str, schema_name: str, ns: int, msg: dict[str, Any]) -> bytes:
        data = json_bytes(msg)
        with self.atomic():
            self.channel(topic, schema_name, fx.schema_bytes(schema_name)).log(data, log_time=ns)
        return data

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
        data = self._publish("/events", fx.LOG, ns, fx.log(ns, level, message))
        if self._events is not None:
            self._events.append(data)

    # --- live view -------------------------------------------------------------------

    def republish(self, topics: Iterable[str] | None = None) -> None:
        """Publish again, at the latest log time, what a client that connects late misses:
        the scene with every vehicle and each whole path (``/scene``), the frames and the
        last message of every model channel (``/tf`` and the rest), the events so far
        (``/events``). ``topics``: only what those topics need (default: everything).

        Meant for a live view: while the file is open, this goes into it too (the same
        entities again, harmless); after :meth:`finish`, to the live clients only.
        """
        wanted = None if topics is None else set(topics)
        ns = self.latest_ns
        with self.atomic():
            if wanted is None or "/scene" in wanted:
                entities = fx.workspace_entities(ns, self.scenario)
                for stream in self._streams.values():
                    entities.append(stream.vehicle(ns))
                    path = stream.whole_path(ns)
                    if path is not None:
                        entities.append(path)
                self._publish("/scene", fx.SCENE_UPDATE, ns, fx.scene_update(entities))
            if wanted is None or "/tf" in wanted:
                self.static_transform(ns)
            if wanted is None:
                for stream in self._streams.values():
                    stream.republish_last(ns)
            if self._events and (wanted is not None and "/events" in wanted):
                events = self.channel("/events", fx.LOG, fx.schema_bytes(fx.LOG))
                for data in self._events:
                    events.log(data, log_time=ns)

    def stop_server(self) -> None:
        """Stop the live server, if any (the file is not affected); a second call, while the
        first still waits for the server, does nothing."""
        server, self.server = self.server, None
        if server is not None:
            server.stop()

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

    def kinematic_observer(self, model: str = "kinematic") -> Observer:
        """An observer for ``nav.simulate(scenario, observer=...)`` that logs every sample
        of ``model`` (``kinematic``, or ``kinematic-drift``: the twin drifting in the wind)."""
        sample = self.stream(model).sample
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

    def flight_rows(self, metres_per_unit: float, model: str = "jsbsim"):
        """A function turning each block ``fdm_bridge.flight.fly`` hands its observer into
        an iterator of its ``(t, row)`` sample rows, with ``/events`` (named by ``model``)
        for the trimmed start and each flag switching on or off (each written once its
        sample has been taken from the iterator). Everything but the writing is done when
        the block comes (clearances at once for the block, against the log's scenario: fly
        that one), so blocks may be consumed later, e.g. by a live view's pacing."""
        from fdm_bridge.flight import FLOAT32_COLUMNS, P_NED, clearances, flight_row
        from fdm_bridge.flight_result import FLIGHT_FLAGS as FLAGS

        state: dict[str, Any] = {}  # the last position and flags of the previous block

        def rows_of(block: np.ndarray) -> Iterator[tuple[float, dict[str, Any]]]:
            p_ned_m = block[:, P_NED]
            clear_obs, clear_bound = clearances(
                self.scenario, metres_per_unit, p_ned_m, state.get("p_ned_m")
            )
            state["p_ned_m"] = p_ned_m[-1:]
            block = block.copy()  # the flight's own: written as the float32 it keeps
            block[:, FLOAT32_COLUMNS] = ch.shortest_decimals(block[:, FLOAT32_COLUMNS])
            items = []
            for sample, obs, bound in zip(
                block.tolist(), clear_obs.tolist(), clear_bound.tolist(), strict=True
            ):
                t, row = sample[0], flight_row(sample, obs, bound)
                notes = []
                if "flags" not in state:
                    notes.append(
                        f"{model}: trimmed start, h = {row['geodetic'][2]:.0f} m, true "
                        f"airspeed {row['airspeed_mps'][0]:.1f} m/s, course "
                        f"{math.degrees(row['course_rad']):.1f} deg, gamma "
                        f"{math.degrees(row['gamma_rad']):.1f} deg"
                    )
                    state["flags"] = [0.0] * len(FLAGS)
                if row["flags"] != state["flags"]:  # the same mostly: skip the loop
                    for name, was, now in zip(FLAGS, state["flags"], row["flags"], strict=True):
                        if bool(now) != bool(was):
                            notes.append(f"{model}: {name} {'on' if now else 'off'}")
                    state["flags"] = row["flags"]
                items.append((t, row, notes))
            return rows(items)

        def rows(items: list) -> Iterator[tuple[float, dict[str, Any]]]:
            for t, row, notes in items:
                yield t, row
                for note in notes:
                    self.event(t, "info", note)

        return rows_of

    def flight_observer(self, metres_per_unit: float, model: str = "jsbsim"):
        """An observer for ``fdm_bridge.flight.fly(..., observer=...)`` logging every sample
        of each block it receives (see :meth:`flight_rows`)."""
        samples = self.stream(model, metres_per_unit=metres_per_unit).samples
        rows_of = self.flight_rows(metres_per_unit, model)

        def observe(block: np.ndarray) -> None:
            samples(rows_of(block))

        return observe

    def flown(self, model: str, arrays: Mapping[str, np.ndarray], metres_per_unit: float) -> None:
        """Log a flight already flown whole (a point-mass rung of the ladder): its result's
        arrays (:meth:`fdm_bridge.flight_result.FlightResult.as_arrays`), every sample."""
        self.stream(model, metres_per_unit=metres_per_unit).samples(
            ch.rows_of_arrays(ch.MODELS[model], arrays)
        )

    def end(self, model: str, status: str, detail: str, start_note: str | None = None,
            safety: dict[str, Any] | None = None) -> None:  # fmt: skip
        """Record how ``model``'s run ended (writes its last held sample)."""
        self.stream(model).end(status, detail, start_note, safety)

    # --- closing ---------------------------------------------------------------------

    def finish(self, summary: Mapping[str, Any]) -> None:
        """Write the summary record and finish the file (streams not ended end with the
        summary's status). A live server keeps serving (:meth:`stop_server`)."""
        if self.closed:
            return
        with self.atomic():
            for stream in self._streams.values():
                stream.end(str(summary.get("status", "unknown")), str(summary.get("detail", "")))
            self.writer.write_metadata("dnfsim.summary", {"json": json_bytes(summary).decode()})
            self.writer.close()
            self.closed = True
            self._restore_ctrl_c()

    def close(self, status: str = "interrupted") -> dict[str, Any] | None:
        """Finish a run that did not reach :meth:`finish` (e.g. Ctrl-C).

        Every open stream ends with ``status``; the summary is regenerated from the logged
        samples (:func:`closing_summary`) and written; the file is finished. Returns that
        summary (``None`` if already closed).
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
                closing_summary(results)
                if results
                else {"status": status, "detail": "no samples logged"}
            )
            self.finish(summary)
        return summary


def closing_summary(results: Mapping[str, Any]) -> dict[str, Any]:
    """The summary of a run closed before its end (Ctrl-C, an error), from its logged
    results, in the shape of every run's (``scenario``, each model's section --
    ``kinematic``, ``kinematic_drift``, ``jsbsim`` ... -- and ``warnings``), without the
    comparison: its path metrics take seconds on a long flight (3.7 s for 250 s of flight
    here) and a Ctrl-C must end the run at once (the samples are all in the file, and
    :func:`dnfsim.compare.closed_loop_summary` of its results gives them)."""
    first = next(iter(results.values()))
    sections = {name.replace("-", "_"): result.summary() for name, result in results.items()}
    return {"scenario": first.scenario.name} | sections | {"warnings": []}
