"""A :class:`~dnfsim.logwriter.RunLog` in a child process, so that logging does not slow the run.

Encoding JSON and writing MCAP costs more per sample than a JSBSim guidance step. With
:class:`BackgroundRunLog` the run's loop only appends the raw observer arguments to a list;
once per ``flush_period_s`` of simulated time the batch goes down a pipe to a forked child
that builds the rows, writes them with a plain :class:`RunLog` and flushes, on the other
core. Same interface and the same file as :class:`RunLog`.

Crash safety is kept: the child writes each batch as it arrives, so a run killed with
SIGKILL leaves a file readable up to the last batch; the child ignores Ctrl-C (the parent
handles it and asks the child to close the file properly).
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import nav
from dnfsim import channels as ch
from dnfsim.logwriter import ClosesOnExit, RunLog


def _serve(conn, parent_end, path: Path, scenario: nav.Scenario, kwargs: dict) -> None:
    """The child: a RunLog fed by the pipe; exits with os._exit (no parent finalizers)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent_end.close()  # else the pipe never reports EOF when the parent dies
    from fdm_bridge.flight import flight_row

    log = RunLog(path, scenario, **kwargs)
    streams: dict[str, Any] = {}
    try:
        while True:
            try:
                msg = conn.recv()
            except EOFError:  # the parent died: keep what was written, no footer
                log.writer.flush()
                log._file.flush()
                break
            kind = msg[0]
            if kind == "kinematic":
                sample = streams.setdefault(kind, log.stream("kinematic")).sample
                for t, n, cmd, clear_obs, clear_bound in msg[1]:
                    sample(t, ch.kinematic_row(n, cmd, clear_obs, clear_bound))
            elif kind == "jsbsim":
                stream = streams.get(kind) or log.stream("jsbsim", metres_per_unit=msg[1])
                streams[kind] = stream
                for args in msg[2]:
                    stream.sample(args[0][0], flight_row(*args))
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


def background_possible() -> bool:
    """A child can be forked safely: the platform forks and this process has one thread."""
    return hasattr(os, "fork") and threading.active_count() == 1


class BackgroundRunLog(ClosesOnExit):
    """:class:`RunLog`'s interface, written by a forked child process.

    Parameters are those of :class:`RunLog`.
    """

    def __init__(self, path: str | Path, scenario: nav.Scenario, **kwargs: Any):
        kwargs.setdefault("start_time_ns", time.time_ns())
        self.path = Path(path)
        self.flush_period_s = kwargs.get("flush_period_s", 1.0)
        ctx = multiprocessing.get_context("fork")
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(
            target=_serve, args=(child, self._conn, self.path, scenario, kwargs)
        )
        self._proc.start()
        child.close()
        self._drains: list = []  # one per observer: sends its pending batch
        self.closed = False

    def _batcher(self, header: tuple):
        batch: list = []
        state = {"next": 0.0}
        send, period = self._conn.send, self.flush_period_s

        def add(t: float, args: tuple) -> None:
            batch.append(args)
            if t >= state["next"]:
                send((*header, batch.copy()))
                batch.clear()
                state["next"] = t + period - 1e-9

        def drain() -> None:
            if batch:
                send((*header, batch.copy()))
                batch.clear()

        self._drains.append(drain)
        return add

    def kinematic_observer(self):
        """Observer for ``nav.simulate``: appends the raw sample; sends once per flush period."""
        add = self._batcher(("kinematic",))

        def observe(t, n, cmd, clear_obs, clear_bound) -> None:
            add(t, (t, n, cmd, clear_obs, clear_bound))

        return observe

    def flight_observer(self, metres_per_unit: float):
        """Observer for ``fdm_bridge.flight.fly``, batched like :meth:`kinematic_observer`."""
        add = self._batcher(("jsbsim", metres_per_unit))

        def observe(rec, cmd, ref, clear_obs, clear_bound) -> None:
            add(rec[0], (rec, cmd, ref, clear_obs, clear_bound))

        return observe

    def _drain(self) -> None:
        for drain in self._drains:
            drain()

    def end(self, model: str, status: str, detail: str) -> None:
        """Record how ``model``'s run ended."""
        self._drain()
        self._conn.send(("end", model, status, detail))

    def event(self, t: float, level: str, message: str) -> None:
        """Publish a ``foxglove.Log`` event."""
        self._conn.send(("event", t, level, message))

    def _stop(self, msg: tuple) -> Any:
        self._drain()
        self._conn.send(msg)
        answer = self._conn.recv()
        self._proc.join()
        self._conn.close()
        self.closed = True
        return answer

    def finish(self, summary: Mapping[str, Any]) -> None:
        """Write the summary record and finish the file; waits for the child."""
        if not self.closed:
            self._stop(("finish", dict(summary)))

    def close(self, status: str = "interrupted") -> dict[str, Any] | None:
        """Finish a run that did not reach :meth:`finish`; returns the regenerated summary."""
        return None if self.closed else self._stop(("close", status))


def open_log(path: str | Path, scenario: nav.Scenario, **kwargs: Any) -> RunLog | BackgroundRunLog:
    """A :class:`BackgroundRunLog` where a child can be forked safely, else a :class:`RunLog`."""
    if background_possible():
        return BackgroundRunLog(path, scenario, **kwargs)
    return RunLog(path, scenario, **kwargs)
