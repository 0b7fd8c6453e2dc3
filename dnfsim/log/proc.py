"""A :class:`~dnfsim.log.writer.RunLog` in a child process, so that logging does not slow the run.

Encoding JSON and writing MCAP costs more per sample than a JSBSim guidance step. With
:class:`BackgroundRunLog` the run's loop only packs its numbers into float64 buffers (the
kinematic observer appends each sample, about a microsecond; a flight hands over the blocks
``fly`` packs anyway); once per ``flush_period_s`` (flights: once per simulated second) a
buffer goes down a pipe to a child process that unpacks it (bit for bit), builds the rows,
writes them with a plain :class:`RunLog` and flushes, on the other core. Same interface
and the same file as :class:`RunLog`.

The child comes from multiprocessing's ``forkserver`` (a small server process started on
first use), not from a fork of the run itself: a forked copy of a big process makes the
run pay a copy-on-write fault for every page it touches afterwards. Crash safety is kept:
the child writes each batch as it arrives, so a run killed with SIGKILL leaves a file
readable up to the last batch; the child ignores Ctrl-C (the parent handles it and asks the
child to close the file properly).
"""

from __future__ import annotations

import multiprocessing
import os
import pickle
import signal
import time
from array import array
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

import nav
from dnfsim.log import channels as ch
from dnfsim.log.reader import LogError
from dnfsim.log.writer import LogBase, RunLog
from fdm_bridge.flight import SAMPLE_FIELDS

N_COMMAND = len(nav.Command._fields)  # width of the law's part of a packed kinematic sample


def _serve(conn, path: Path, scenario: nav.Scenario, kwargs: dict) -> None:
    """The child: a RunLog fed by the pipe; exits with os._exit (no parent finalizers)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    log = RunLog(path, scenario, **kwargs)
    m = len(scenario.workspace.obstacles)
    streams: dict[str, Any] = {}
    try:
        while True:
            try:
                msg = conn.recv()
            except (EOFError, OSError, pickle.UnpicklingError):  # the parent died: keep what
                # was written, no footer (the reader recovers it as an incomplete run)
                log.writer.flush()
                log._file.flush()
                break
            kind = msg[0]
            if kind == "kinematic":
                sample = streams.setdefault(kind, log.stream("kinematic")).sample
                for v in _rows(msg[1], 1 + 6 + N_COMMAND + m + 1):
                    cmd = nav.Command(*v[7 : 7 + N_COMMAND])
                    sample(v[0], ch.kinematic_row(v[1:7], cmd, v[7 + N_COMMAND : -1], v[-1]))
            elif kind == "jsbsim":
                observe = streams.get(kind) or log.flight_observer(msg[1])
                streams[kind] = observe
                observe(np.frombuffer(msg[2]).reshape(-1, len(SAMPLE_FIELDS)))
            elif kind == "end":
                log.end(*msg[1:])
            elif kind == "event":
                log.event(*msg[1:])
            elif kind == "finish":
                log.finish(msg[1])
                conn.send(None)
                break
            elif kind == "close":
                conn.send(log.close(msg[1]))
                break
    finally:
        os._exit(0)


def _rows(packed: bytes, width: int) -> list[list[float]]:
    """Unpack a batch of fixed-width float64 sample records (exact: no rounding)."""
    return np.frombuffer(packed, dtype=np.float64).reshape(-1, width).tolist()


def background_possible() -> bool:
    """The platform has the ``forkserver`` start method (Linux, macOS) and this process may
    have children (a daemonic process, e.g. a Dask worker, may not)."""
    return (
        "forkserver" in multiprocessing.get_all_start_methods()
        and not multiprocessing.current_process().daemon
    )


class BackgroundRunLog(LogBase):
    """:class:`RunLog`'s interface, written by a child process.

    Parameters are those of :class:`RunLog`.
    """

    def __init__(self, path: str | Path, scenario: nav.Scenario, **kwargs: Any):
        kwargs.setdefault("start_time_ns", time.time_ns())
        self.path = Path(path)
        self.flush_period_s = kwargs.get("flush_period_s", 1.0)
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(["dnfsim.log.proc"])  # imported once, in the server
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(target=_serve, args=(child, self.path, scenario, kwargs))
        self._proc.start()
        child.close()
        self._drains: list = []  # one per observer: sends its pending batch
        self.closed = False
        self._defer_ctrl_c()  # a Ctrl-C inside send() would leave half a message on the pipe

    def _batcher(self, header: tuple):
        """A float64 buffer for one model's samples; sent (as bytes) once per flush period."""
        buf = array("d")
        state = {"next": 0.0}
        send, period = self._conn.send, self.flush_period_s

        def sent(t: float) -> None:
            if t >= state["next"]:
                drain()
                state["next"] = t + period - 1e-9

        def drain() -> None:
            if buf:
                with self.atomic():
                    send((*header, buf.tobytes()))
                    del buf[:]

        self._drains.append(drain)
        return buf, sent

    def kinematic_observer(self):
        """Observer for ``nav.simulate``: packs the raw sample; sends once per flush period."""
        buf, sent = self._batcher(("kinematic",))
        append, extend = buf.append, buf.extend

        def observe(t, n, cmd, clear_obs, clear_bound) -> None:
            append(t)
            extend(n)
            extend(cmd)
            extend(clear_obs)
            append(clear_bound)
            sent(t)

        return observe

    def flight_observer(self, metres_per_unit: float):
        """Observer for ``fdm_bridge.flight.fly``: each block it receives (one per simulated
        second) goes down the pipe as it is."""

        def observe(block: np.ndarray) -> None:
            with self.atomic():
                self._conn.send(("jsbsim", metres_per_unit, block.tobytes()))

        return observe

    def _drain(self) -> None:
        for drain in self._drains:
            drain()

    def end(self, model: str, status: str, detail: str) -> None:
        """Record how ``model``'s run ended."""
        self._drain()
        with self.atomic():
            self._conn.send(("end", model, status, detail))

    def event(self, t: float, level: str, message: str) -> None:
        """Publish a ``foxglove.Log`` event."""
        with self.atomic():
            self._conn.send(("event", t, level, message))

    def _stop(self, msg: tuple) -> Any:
        self._drain()
        with self.atomic():
            try:
                self._conn.send(msg)
                answer = self._conn.recv()
            except (EOFError, OSError) as err:
                raise LogError(f"{self.path}: the log writer process died ({err})") from None
            finally:
                self._proc.join()
                self._conn.close()
                self.closed = True
                self._restore_ctrl_c()
        return answer

    def finish(self, summary: Mapping[str, Any]) -> None:
        """Write the summary record and finish the file; waits for the child."""
        if not self.closed:
            self._stop(("finish", dict(summary)))

    def close(self, status: str = "interrupted") -> dict[str, Any] | None:
        """Finish a run that did not reach :meth:`finish`; returns the regenerated summary."""
        return None if self.closed else self._stop(("close", status))


def open_log(path: str | Path, scenario: nav.Scenario, **kwargs: Any) -> RunLog | BackgroundRunLog:
    """A :class:`BackgroundRunLog` where the platform allows it, else a :class:`RunLog`."""
    if background_possible():
        return BackgroundRunLog(path, scenario, **kwargs)
    return RunLog(path, scenario, **kwargs)
