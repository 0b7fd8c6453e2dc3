"""A :class:`~dnfsim.log.writer.RunLog` in a child process, so that logging does not slow the
run; and the pacing of a live view.

Encoding JSON and writing MCAP costs more per sample than a JSBSim guidance step. With
:class:`BackgroundRunLog` the run's loop only packs its numbers into float64 buffers (the
kinematic observer appends each sample, about a microsecond; a flight hands over the blocks
``fly`` packs anyway); once per ``flush_period_s`` (flights: once per simulated second) a
buffer goes down a pipe to a child process that unpacks it (bit for bit), builds the rows,
writes them with a plain :class:`RunLog` and flushes, on the other core (the child's side:
:mod:`dnfsim.log.writer_process`; this module is the run's side). Same interface
and the same file as :class:`RunLog`.

The child is a fork of the run on Linux (:func:`start_method`): it starts in about 3 ms,
where a ``forkserver`` child first costs its server's start (a fresh interpreter importing
numpy, the SDK, ...: 190-260 ms here, more than a whole 120 s flight), measured by
``benchmarks/bench_closed_loop.py``; the price of the fork is a copy-on-write fault for each
page of the run's memory first written while the child lives (about 1500 in a 120 s flight,
3.5-4.5 us each here: 5-7 ms; a warm forkserver child costs the run none, so a process
writing dozens of logs would do better with one, a single ``dnfsim run`` much worse). The
child touches nothing the run uses: it closes the parent's end of the pipe, builds its own
``foxglove.Context`` and never returns into the run's code (it ends with ``os._exit``).
Other POSIX systems use ``forkserver`` (fork without exec is unsafe with macOS system
libraries).

Crash safety is kept: the child writes each batch as it arrives, so a run killed with SIGKILL
leaves a file readable up to the last batch; the child ignores Ctrl-C (the parent handles it
and asks the child to close the file properly). A Ctrl-C at any moment cannot leave the child
waiting for a parent that has given up on it (which would hang the parent's exit, where
multiprocessing joins its children): a Ctrl-C while the child starts ends it before the
error goes on, and at the parent's exit a log left open closes the pipe first, so that the
child keeps what it was sent and exits. The child stops its live server before it exits,
so clients get a WebSocket close frame (not a dropped connection, code 1006).

Live view (``live=LiveOptions(...)``, :mod:`dnfsim.log.live`): the child also serves the
messages over WebSocket. Paced (``speed > 0``), the parent waits before handing over a block
of the run's own model until the block's first sample is due, and the child queues
everything on a :class:`~dnfsim.log.live.Timeline` that writes each sample when it is due
(a twin's samples wait for the run's clock); at :meth:`BackgroundRunLog.finish` the child
writes what is left on time, finishes the file and keeps serving until
:func:`dnfsim.log.live.serve_until_interrupted` (or the end of the process) stops it.
"""

from __future__ import annotations

import atexit
import contextlib
import multiprocessing
import signal
import sys
import time
import warnings
from array import array
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

import nav
from dnfsim.log import live as lv
from dnfsim.log.base import LogBase, default_twins
from dnfsim.log.reader import LogError
from dnfsim.log.writer import RunLog
from dnfsim.log.writer_process import serve
from fdm_bridge.flight import SAMPLE_FIELDS

_T = SAMPLE_FIELDS.index("t_s")  # the time's column in a flight block
SERVER_START_TIMEOUT_S = 30.0


def start_method() -> str | None:
    """How the writer child is started: ``fork`` on Linux, ``forkserver`` on other POSIX
    systems, ``None`` where neither exists (Windows: the log is written in process)."""
    methods = multiprocessing.get_all_start_methods()
    if sys.platform.startswith("linux") and "fork" in methods:
        return "fork"
    return "forkserver" if "forkserver" in methods else None


def background_possible() -> bool:
    """The platform can start the writer child (:func:`start_method`) and this process may
    have children (a daemonic process, e.g. a Dask worker, may not)."""
    return start_method() is not None and not multiprocessing.current_process().daemon


@contextlib.contextmanager
def _sigint_blocked() -> Iterator[None]:
    """SIGINT held back while the child is forked (it unblocks it once it ignores it)."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


class BackgroundRunLog(LogBase):
    """:class:`RunLog`'s interface, written by a child process.

    Parameters are those of :class:`RunLog`; with ``live`` the child serves the run live and
    this prints where (``ws://HOST:PORT``) once the server listens. Raises
    :class:`~dnfsim.log.live.LiveError` when it cannot.
    """

    def __init__(
        self,
        path: str | Path,
        scenario: nav.Scenario,
        *,
        live: lv.LiveOptions | None = None,
        **kwargs: Any,
    ):
        kwargs.setdefault("start_time_ns", time.time_ns())
        twins = kwargs.get("twins")
        kwargs["twins"] = tuple(
            default_twins(kwargs.get("aircraft_profile")) if twins is None else twins
        )
        self.path = Path(path)
        self.flush_period_s = kwargs.get("flush_period_s", 1.0)
        self.twins: tuple[str, ...] = kwargs["twins"]
        self.live = live
        self._clock = lv.Clock(live.speed) if live is not None and live.paced else None
        self._interrupted = False  # a Ctrl-C went through a pacing wait: stop waiting
        method = start_method()
        ctx = multiprocessing.get_context(method)
        if method == "forkserver":
            ctx.set_forkserver_preload(["dnfsim.log.proc"])  # imported once, in the server
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(
            target=serve,
            args=(child, self._conn, self.path, scenario, kwargs, live),
            name="dnfsim-log-writer",
        )
        for stream in (sys.stdout, sys.stderr):  # a forked child must not repeat their buffers
            stream.flush()
        self._drains: list = []  # one per observer: sends its pending batch
        self.closed = False
        self.url: str | None = None
        with _sigint_blocked(), warnings.catch_warnings():
            # Python >= 3.12 warns about any fork of a process with threads (numpy's BLAS
            # pool has some). The child runs only the writer's code: no lock another thread
            # of the run may hold (no logging, no BLAS; it prints only a traceback, last).
            warnings.filterwarnings("ignore", ".*multi-threaded, use of fork", DeprecationWarning)
            self._proc.start()
            child.close()
            atexit.register(self._abandon)  # after multiprocessing's handler: runs before it
        try:
            if live is not None:
                self._await_server(live)
            self._defer_ctrl_c()  # a Ctrl-C inside send() would leave half a message
        except BaseException:  # Ctrl-C (or an error) before the caller holds the log
            if not self.closed:
                self.closed = True
                self._end_child()
            atexit.unregister(self._abandon)
            raise

    def _abandon(self) -> None:
        """At the parent's exit, a log never closed (a Ctrl-C between two of its calls):
        close the pipe so the child keeps what it has and exits (multiprocessing joins it
        next)."""
        if not self.closed:
            self.closed = True
            self._conn.close()

    def _await_server(self, live: lv.LiveOptions) -> None:
        """Wait for the child's server to listen; print where to connect."""
        answer: tuple = ("error", "the log writer process did not start its server")
        try:
            if self._conn.poll(SERVER_START_TIMEOUT_S):
                answer = self._conn.recv()
        except (EOFError, OSError):
            answer = ("error", "the log writer process died")
        if answer[0] != "live":
            self._end_child()
            self.closed = True
            raise lv.LiveError(answer[1])
        _, port, app_url = answer
        self.url = lv.url(live.host, port)
        pace = f"{live.speed:g}x real time" if live.paced else "as fast as possible"
        print(f"live view on {self.url}: in Foxglove, Open connection > Foxglove WebSocket > "
              f"{self.url} (or open {app_url}); layout: docs/foxglove-layout.json; "
              f"pacing {pace}", flush=True)  # fmt: skip

    def _pace(self, model: str, t: float) -> None:
        """Paced live view: wait until ``t`` (a block's first sample) is due, for the run's
        own models (not twins); outside :meth:`atomic`, so Ctrl-C stops the wait."""
        if self._clock is None or model in self.twins or self._interrupted:
            return
        try:
            self._clock.wait(t)
        except KeyboardInterrupt:
            self._interrupted = True
            raise

    def _batcher(self, model: str):
        """A float64 buffer for one kinematic model's samples; sent (as bytes) once per
        flush period."""
        buf = array("d")
        state = {"next": 0.0}
        send, period = self._conn.send, self.flush_period_s

        def sent(t: float) -> None:
            if t >= state["next"]:
                drain()
                state["next"] = t + period - 1e-9

        def drain() -> None:
            if buf:
                self._pace(model, buf[0])
                with self.atomic():
                    send(("kinematic", model, buf.tobytes()))
                    del buf[:]

        self._drains.append(drain)
        return buf, sent

    def kinematic_observer(self, model: str = "kinematic"):
        """Observer for ``nav.simulate``: packs the raw sample; sends once per flush period."""
        buf, sent = self._batcher(model)
        extend = buf.extend

        def observe(t, n, cmd, clear_obs, clear_bound) -> None:
            # one extend per sample: a Ctrl-C (raised between bytecodes, never inside the C
            # call) cannot leave half a sample in the buffer for the close to send; the
            # layout is writer_process.KINEMATIC_PACKED
            extend((t, *n, *cmd, *clear_obs, clear_bound))
            sent(t)

        return observe

    def flight_observer(self, metres_per_unit: float, model: str = "jsbsim"):
        """Observer for ``fdm_bridge.flight.fly``: each block it receives (one per simulated
        second) goes down the pipe as it is."""

        def observe(block: np.ndarray) -> None:
            self._pace(model, float(block[0, _T]))
            with self.atomic():
                self._conn.send(("flight", model, metres_per_unit, block.tobytes()))

        return observe

    def flown(self, model: str, arrays: Mapping[str, np.ndarray], metres_per_unit: float) -> None:
        """:meth:`RunLog.flown`: the whole flight's arrays go down the pipe."""
        self._drain()
        with self.atomic():
            self._conn.send(("flown", model, metres_per_unit, dict(arrays)))

    def _drain(self) -> None:
        for drain in self._drains:
            drain()

    def end(self, model: str, status: str, detail: str, start_note: str | None = None,
            safety: dict[str, Any] | None = None) -> None:  # fmt: skip
        """Record how ``model``'s run ended."""
        self._drain()
        with self.atomic():
            self._conn.send(("end", model, status, detail, start_note, safety))

    def event(self, t: float, level: str, message: str) -> None:
        """Publish a ``foxglove.Log`` event."""
        with self.atomic():
            self._conn.send(("event", t, level, message))

    def _stop(self, msg: tuple, *, paced: bool) -> Any:
        """Send ``finish`` or ``close`` and wait for the child's answer. ``paced``: the child
        may take the rest of the run's wall time to answer; Ctrl-C then makes it hurry
        (writes the rest at once and finishes the file) and is raised after that."""
        self._drain()
        interrupted = False
        try:
            with self.atomic():
                self._conn.send(msg)
            if not paced:
                with self.atomic():
                    return self._conn.recv()
            while True:
                try:
                    while not self._conn.poll(0.25):
                        if not self._proc.is_alive():
                            raise EOFError("exited")
                    answer = self._conn.recv()
                    break
                except KeyboardInterrupt:
                    interrupted = True
                    with self.atomic():
                        self._conn.send(("hurry",))
        except (EOFError, OSError) as err:
            self._end_child()
            raise LogError(f"{self.path}: the log writer process died ({err})") from None
        finally:
            self.closed = True
            self._restore_ctrl_c()
            atexit.unregister(self._abandon)
        if interrupted:
            self._end_child()
            raise KeyboardInterrupt
        return answer

    def _end_child(self, wait: bool = True) -> None:
        """Close the pipe (the child ends on it) and reap the child; ``wait=False`` when it
        has answered a ``finish`` and exits by itself (the run need not wait for the end of
        its process, 0.1-2 ms: multiprocessing reaps it later)."""
        self._conn.close()
        if not wait:
            return
        self._proc.join(10.0)
        if self._proc.is_alive():
            self._proc.terminate()
            self._proc.join()

    def finish(self, summary: Mapping[str, Any]) -> None:
        """Write the summary record and finish the file; waits for the child. With a live
        view, the child keeps serving (:func:`dnfsim.log.live.serve_until_interrupted`)."""
        if self.closed:
            return
        if self.url is not None:
            # registered before the child is asked to finish: once it has, it serves on until
            # the pipe closes, and a Ctrl-C landing between its answer and this call left the
            # pipe open and the run's exit waiting for the child forever (1 run in 200 here)
            with self.atomic():
                lv.linger(self.url, self._end_child)
        self._stop(("finish", dict(summary)), paced=self._clock is not None)
        if self.url is None:
            self._end_child(wait=False)

    def close(self, status: str = "interrupted") -> dict[str, Any] | None:
        """Finish a run that did not reach :meth:`finish`; returns the regenerated summary."""
        if self.closed:
            return None
        self._interrupted = True  # no more pacing waits
        answer = self._stop(("close", status), paced=False)
        self._end_child()
        return answer


def open_log(
    path: str | Path,
    scenario: nav.Scenario,
    *,
    live: lv.LiveOptions | None = None,
    **kwargs: Any,
) -> RunLog | BackgroundRunLog:
    """A :class:`BackgroundRunLog` where the platform allows it, else a :class:`RunLog`.

    ``live``: serve the run to Foxglove as it goes (:mod:`dnfsim.log.live`); needs the
    writer process (raises :class:`~dnfsim.log.live.LiveError` where there is none, e.g. in a
    daemonic process or on Windows).
    """
    if background_possible():
        return BackgroundRunLog(path, scenario, live=live, **kwargs)
    if live is not None:
        raise lv.LiveError("--live: needs the log writer process, which cannot start here")
    return RunLog(path, scenario, **kwargs)
