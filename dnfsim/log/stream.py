"""The samples of one model going into a run's log: each sample as its channels' messages,
its frame transform and location fix, the path drawn in segments, the end record.

Made by :meth:`dnfsim.log.writer.RunLog.stream`; the messages of a sample row are built by
:func:`dnfsim.log.channels.messages_for_sample`. A *twin* (the kinematic model beside a
flight) is drawn as a translucent ghost (:data:`GHOST_ALPHA`).
"""

from __future__ import annotations

import math
from array import array
from collections.abc import Iterable, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
import orjson

from dnfsim.log import channels as ch
from dnfsim.log import foxglove as fx

if TYPE_CHECKING:
    from dnfsim.log.writer import RunLog

_JSON_OPTS = orjson.OPT_SERIALIZE_NUMPY | orjson.OPT_NON_STR_KEYS
GHOST_ALPHA = 0.35
"""Opacity of a twin's vehicle in the scene (its path: twice that)."""
FULL_PATH_POINTS = 20_000
"""At most this many points in the whole-path entity a live view republishes."""


def json_bytes(obj: Any) -> bytes:
    """A message or record value as the log writes it (orjson; numpy values, non-string
    keys)."""
    return orjson.dumps(obj, option=_JSON_OPTS)


def _thinned(points: array, limit: int) -> list[tuple[float, float, float]]:
    """The (x, y, z) points of a flat array, at most about ``limit`` of them (every k-th and
    the last)."""
    xyz = np.frombuffer(points, dtype=np.float64).reshape(-1, 3)
    step = max(1, math.ceil(len(xyz) / limit))
    keep = xyz[::step] if (len(xyz) - 1) % step == 0 else np.vstack([xyz[::step], xyz[-1:]])
    return [tuple(p) for p in keep.tolist()]


ChannelArgs = tuple[str, str, bytes]
"""``(topic, schema name, JSON schema)``: the arguments of
:meth:`~dnfsim.log.writer.RunLog.channel`."""
TF_CHANNEL: ChannelArgs = ("/tf", fx.FRAME_TRANSFORM, fx.schema_bytes(fx.FRAME_TRANSFORM))


def sample_channels(spec: ch.ModelSpec) -> list[ChannelArgs]:
    """The channels of ``spec``'s sample rows, in the order of their messages."""
    return [(c.topic, c.schema_name, c.schema_bytes()) for c in spec.channels]


def location_channel(spec: ch.ModelSpec) -> ChannelArgs:
    """``/<model>/location``, the ``foxglove.LocationFix`` of a model with a geodetic pose."""
    return (f"/{spec.name}/location", fx.LOCATION_FIX, fx.schema_bytes(fx.LOCATION_FIX))


def model_channels(spec: ch.ModelSpec) -> list[ChannelArgs]:
    """Every channel a :class:`ModelStream` of ``spec`` writes."""
    fix = [location_channel(spec)] if spec.pose.geodetic else []
    return [*sample_channels(spec), TF_CHANNEL, *fix]


class ModelStream:
    """The samples of one model going into a :class:`~dnfsim.log.writer.RunLog` (made by
    :meth:`~dnfsim.log.writer.RunLog.stream`)."""

    def __init__(self, log: RunLog, spec: ch.ModelSpec, position_scale: float):
        self._log = log
        self.spec = spec
        self._scale = position_scale
        channels = [log.channel(*c) for c in sample_channels(spec)]
        # foxglove.Channel.base.log(bytes, log_time) is the SDK's native log call that
        # foxglove.Channel.log wraps (type checks, keywords): 1.7 instead of 2.2 us a message
        # (benchmarks/bench_mcap.py), and a sample writes five or six messages
        self._logs = [c.base.log for c in channels]
        self._tf = log.channel(*TF_CHANNEL)
        self._fix = log.channel(*location_channel(spec)) if spec.pose.geodetic else None
        self._log_tf = self._tf.base.log
        self._log_fix = None if self._fix is None else self._fix.base.log
        self._channels = channels
        ghost = spec.name in log.twins
        r, g, b, a = spec.color
        self.color = (r, g, b, GHOST_ALPHA) if ghost else (r, g, b, a)
        self._path_color = (r, g, b, 2 * GHOST_ALPHA if ghost else 0.9)
        self._count = 0
        self._pending: tuple[float, Mapping[str, Any]] | None = None
        self._next_flush: float | None = None
        self._path: list[tuple[float, float, float]] = []
        self._segments = 0
        # live view only: the whole path and the last sample's messages, to publish again
        self._trail: array | None = array("d") if log.server is not None else None
        self._last: tuple[list[tuple[str, bytes]], bytes, bytes | None] | None = None
        self.last_t: float | None = None
        self.ended = False
        log.scene([self.vehicle(log.start_time_ns)])

    def vehicle(self, ns: int) -> dict[str, Any]:
        """The vehicle's scene entity (locked to its body frame)."""
        radius = (
            self._log.scenario.workspace.vehicle_radius
            or 0.01 * self._log.scenario.workspace.radius
        )
        return fx.vehicle_entity(ns, self.spec.body_frame, radius, self.color)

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

    def _write_records(self, t: float, row: Mapping[str, Any]) -> None:
        log, spec = self._log, self.spec
        ns = log.start_time_ns + round(t * 1e9)
        messages = ch.messages_for_sample(spec, t, row)
        for write, (_, data) in zip(self._logs, messages, strict=True):
            write(data, ns)
        (p_attr, p_col), (a_attr, a_col) = spec.pose.position, spec.pose.attitude
        pos = row[p_attr]
        s = self._scale
        point = (pos[p_col] * s, pos[p_col + 1] * s, pos[p_col + 2] * s)
        att = row[a_attr]
        q = fx.quaternion_from_euler(att[a_col], att[a_col + 1], att[a_col + 2])
        tf = json_bytes(fx.frame_transform(ns, fx.NED_FRAME, spec.body_frame, point, q))
        self._log_tf(tf, ns)
        fix = None
        if self._log_fix is not None and spec.pose.geodetic is not None:
            g_attr, g_col = spec.pose.geodetic
            g = row[g_attr]
            lat, lon = math.degrees(g[g_col]), math.degrees(g[g_col + 1])
            fix = json_bytes(fx.location_fix(ns, spec.body_frame, lat, lon, g[g_col + 2]))
            self._log_fix(fix, ns)
        self._path.append(point)
        if self._trail is not None:
            self._trail.extend(point)
            self._last = (messages, tf, fix)
        if ns > log.latest_ns:
            log.latest_ns = ns
        self.last_t = t
        if self._next_flush is None or t >= self._next_flush:
            self._flush(t)

    def _flush(self, t: float) -> None:
        log = self._log
        ns = log.start_time_ns + round(t * 1e9)
        if len(self._path) >= 2:
            line = fx.line_strip(self._path, self._path_color, 2.0)
            name = f"{self.spec.name}/path/{self._segments}"
            log.scene([fx.entity(ns, fx.NED_FRAME, name, lines=[line])], ns)
            self._segments += 1
            self._path = self._path[-1:]
        log.static_transform(ns)
        log.writer.flush()
        self._next_flush = t + log.flush_period_s - 1e-9

    def whole_path(self, ns: int) -> dict[str, Any] | None:
        """The path flown so far as one scene entity (live view only; thinned to at most
        about :data:`FULL_PATH_POINTS` points), ``None`` before two samples."""
        if self._trail is None or len(self._trail) < 6:
            return None
        points = _thinned(self._trail, FULL_PATH_POINTS)
        line = fx.line_strip(points, self._path_color, 2.0)
        return fx.entity(ns, fx.NED_FRAME, f"{self.spec.name}/path/all", lines=[line])

    def republish_last(self, ns: int) -> None:
        """Publish the last sample's messages again at log time ``ns`` (live view only)."""
        if self._last is None:
            return
        messages, tf, fix = self._last
        for channel, (_, data) in zip(self._channels, messages, strict=True):
            channel.log(data, log_time=ns)
        self._tf.log(tf, log_time=ns)
        if fix is not None and self._fix is not None:
            self._fix.log(fix, log_time=ns)

    def end(self, status: str, detail: str, start_note: str | None = None,
            safety: dict[str, Any] | None = None) -> None:  # fmt: skip
        """Write the held last sample, the path, an event and the ``dnfsim.end`` record
        (with the flight's ``start_note``: how its trimmed start differs from the one
        asked; and ``safety``: the safety layer's measured premise, JSON)."""
        with self._log.atomic():
            self._end(status, detail, start_note, safety)

    def _end(self, status: str, detail: str, start_note: str | None = None,
             safety: dict[str, Any] | None = None) -> None:  # fmt: skip
        if self.ended:
            return
        if self._pending is not None:
            self._write_records(*self._pending)
            self._pending = None
        t = self.last_t if self.last_t is not None else 0.0
        level = "info" if status in ("arrived", "captured") else "warning"
        self._log.event(t, level, f"{self.spec.name}: {status} ({detail})")
        record = {"status": status, "detail": detail, "samples": str(self._count)}
        if start_note:
            record["start_note"] = start_note
        if safety is not None:
            record["safety"] = orjson.dumps(safety).decode()
        self._log.writer.write_metadata(f"dnfsim.end.{self.spec.name}", record)
        self._flush(t)
        self.ended = True
