"""The log writer process: the child of a :class:`~dnfsim.log.proc.BackgroundRunLog`,
a plain :class:`~dnfsim.log.writer.RunLog` fed by the pipe.

It unpacks each batch the parent sends (bit for bit), builds the rows and writes them, at
once or, with a paced live view, through a :class:`~dnfsim.log.live.Timeline` that writes
each sample when it is due. It ignores Ctrl-C (the parent handles it and asks it to close
the file), touches nothing of the run's and never returns into the run's code (it ends with
``os._exit``); when the parent's end of the pipe closes it keeps what it was sent. How the
child is started and why: :mod:`dnfsim.log.proc`.
"""

from __future__ import annotations

import os
import pickle
import signal
import threading
import time
import traceback
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

import nav
from dnfsim.log import channels as ch
from dnfsim.log import live as lv
from dnfsim.log.writer import RunLog
from fdm_bridge.flight import SAMPLE_FIELDS


def serve(conn, parent_end, path: Path, scenario: nav.Scenario, kwargs: dict, live) -> None:
    """The child's body (the target of its process): a RunLog fed by the pipe ``conn``
    (``parent_end``: the parent's end, closed here); exits with os._exit (no parent
    finalizers)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    parent_end.close()  # else the child would never see the parent's end close (SIGKILL)
    code = 0
    try:
        try:
            log = RunLog(path, scenario, live=live, **kwargs)
        except lv.LiveError as err:
            conn.send(("error", str(err)))
            return
        if log.server is not None:
            conn.send(("live", log.server.port, log.server.app_url()))
        try:
            _Writer(conn, log, live).run()
        finally:
            _stop_server(log)  # a close frame to every client
    except (BrokenPipeError, ConnectionResetError):  # the parent gave up on the child first
        pass
    except BaseException:
        traceback.print_exc()
        code = 1
    finally:
        os._exit(code)


SERVER_STOP_S = 2.0
"""How long the child waits for its live server to stop. foxglove-sdk sends each client its
close frame after everything queued for it, so a client that has stopped reading (its socket
full) holds the stop: the run's exit then waited 10 s for this process and that client got
no close frame anyway (1006). Past this wait the child exits and such a client's connection
drops; a client that reads gets its close frame within milliseconds."""


def _stop_server(log: RunLog) -> None:
    """:meth:`RunLog.stop_server`, waiting at most :data:`SERVER_STOP_S`."""
    stopper = threading.Thread(target=log.stop_server, name="dnfsim-server-stop", daemon=True)
    stopper.start()
    stopper.join(SERVER_STOP_S)


KINEMATIC_PACKED: tuple[tuple[str, int | None], ...] = (
    ("t", 1),
    ("state", 6),
    ("command", len(nav.Command._fields)),
    ("clearance_obstacles", None),  # one per obstacle
    ("clearance_boundary", 1),
)
"""A packed kinematic sample, part -> width: what
:meth:`~dnfsim.log.proc.BackgroundRunLog.kinematic_observer` packs,
``(t, *n, *command, *clearance_obstacles, clearance_boundary)``, and this process unpacks."""


def kinematic_packing(obstacles: int) -> dict[str, slice]:
    """Each part of :data:`KINEMATIC_PACKED` -> its slice of a packed sample, for a
    workspace of ``obstacles`` obstacles (the last entry, ``"width"``, spans the sample)."""
    parts, at = {}, 0
    for name, width in KINEMATIC_PACKED:
        n = obstacles if width is None else width
        parts[name], at = slice(at, at + n), at + n
    return parts | {"width": slice(0, at)}


def _kinematic_rows(packed: bytes, m: int) -> Iterator[tuple[float, dict[str, Any]]]:
    """The ``(t, row)`` of a batch of packed kinematic samples (exact: no rounding), their
    parts by :func:`kinematic_packing`."""
    at = kinematic_packing(m)
    t, state, command = at["t"].start, at["state"], at["command"]
    clear_obs, clear_bound = at["clearance_obstacles"], at["clearance_boundary"].start
    width = at["width"].stop
    for v in np.frombuffer(packed, dtype=np.float64).reshape(-1, width).tolist():
        yield v[t], ch.kinematic_row(v[state], v[command], v[clear_obs], v[clear_bound])


class _Writer:
    """The child's loop: the parent's messages applied to the RunLog, at once or (paced live
    view) through a :class:`~dnfsim.log.live.Timeline`."""

    def __init__(self, conn, log: RunLog, live: lv.LiveOptions | None):
        self.conn, self.log = conn, log
        self.timeline = (
            lv.Timeline(lv.Clock(live.speed), log.twins)
            if live is not None and live.paced
            else None
        )
        self.obstacles = len(log.scenario.workspace.obstacles)
        self.flight_rows: dict[str, Any] = {}
        self.finishing: dict[str, Any] | None = None  # the summary, once asked to finish

    def run(self) -> None:
        log = self.log
        while True:
            try:
                msg = self._receive()
            except (EOFError, OSError, pickle.UnpicklingError):  # the parent died: keep what
                # it sent, no footer (the reader recovers it as an incomplete run)
                if not log.closed:
                    if self.timeline is not None:
                        self.timeline.hurry()
                        self.timeline.pump()
                    log.writer.flush()
                return
            if msg is not None and self._apply(msg):
                break
            if self.finishing is not None and not (self.timeline and self.timeline.pending):
                log.finish(self.finishing)
                self.conn.send(None)
                break
        if log.server is not None and log.closed and self.finishing is not None:
            self._linger()

    def _receive(self) -> tuple | None:
        """The next message; with a live view, ``None`` when it is time to write or to
        publish something again instead."""
        if self.log.server is None:
            return self.conn.recv()
        timeout = 0.25
        if self.timeline is not None:
            due = self.timeline.pump()
            if due is not None:
                timeout = min(timeout, max(0.0, due - time.monotonic()))
        topics = self.log.subscriptions.take() & {"/scene"}
        if topics:
            self.log.republish(topics)
        return self.conn.recv() if self.conn.poll(timeout) else None

    def _apply(self, msg: tuple) -> bool:
        """Apply one message; True when the child is done (the file is closed)."""
        log, timeline, kind = self.log, self.timeline, msg[0]
        if kind in ("kinematic", "flight", "flown"):
            model = msg[1]
            if kind == "kinematic":
                stream = log.stream(model)
                rows = _kinematic_rows(msg[2], self.obstacles)
            elif kind == "flight":
                mpu, packed = msg[2], msg[3]
                stream = log.stream(model, metres_per_unit=mpu)
                if model not in self.flight_rows:
                    self.flight_rows[model] = log.flight_rows(mpu, model)
                rows_of = self.flight_rows[model]
                rows = rows_of(np.frombuffer(packed).reshape(-1, len(SAMPLE_FIELDS)))
            else:
                mpu, arrays = msg[2], msg[3]
                stream = log.stream(model, metres_per_unit=mpu)
                rows = ch.rows_of_arrays(ch.MODELS[model], arrays)
            if timeline is None:
                stream.samples(rows)
            else:
                timeline.rows(model, rows, stream.samples)
        elif kind == "end":
            _, model, status, detail, note, safety = msg
            if timeline is None:
                log.end(model, status, detail, note, safety)
            else:
                timeline.call(model, lambda: log.end(model, status, detail, note, safety))
        elif kind == "event":
            _, t, level, message = msg
            if timeline is None:
                log.event(t, level, message)
            else:
                timeline.at(t, lambda: log.event(t, level, message))
        elif kind == "finish":
            self.finishing = msg[1]
            if timeline is not None:
                timeline.start_if_idle()
        elif kind == "hurry" and timeline is not None:
            timeline.hurry()
        elif kind == "close":
            if timeline is not None:
                timeline.hurry()
                timeline.pump()
            self.conn.send(log.close(msg[1]))
            return True
        return False

    def _linger(self) -> None:
        """After the file is finished: serve on, publishing the scene again now and then
        and whenever a client subscribes, until the parent closes its end of the pipe."""
        log, next_time = self.log, 0.0
        try:
            while True:
                topics = log.subscriptions.take()
                if topics or time.monotonic() >= next_time:
                    log.republish()
                    if "/events" in topics:
                        log.republish({"/events"})
                    next_time = time.monotonic() + lv.REPUBLISH_PERIOD_S
                if self.conn.poll(0.1):  # readable only once the parent has closed it
                    return
        finally:
            _stop_server(log)
