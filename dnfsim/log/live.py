"""The live view: a Foxglove WebSocket server on the log's own calls, paced at a chosen speed.

``dnfsim run ... --live`` (and ``dnfsim kinematic ... --live``) passes a :class:`LiveOptions`
to :func:`dnfsim.log.proc.open_log`. The log writer then starts a Foxglove WebSocket server
(:func:`start_server`) on the same ``foxglove.Context`` as the MCAP file, so every message
goes to ``run.mcap`` and to every connected Foxglove client through the same ``log`` call.
In Foxglove: *Open connection* -> *Foxglove WebSocket* -> ``ws://127.0.0.1:8765``.

Pacing (``speed`` x real time; ``speed = 0``: as fast as possible, no pacing)
------------------------------------------------------------------------------
A :class:`Clock` maps simulation time to wall time. It starts with the first sample of the
model being simulated (the flight in a ``dnfsim run``, the kinematic model in a ``dnfsim
kinematic``); a *twin* (the kinematic twin of a flight, simulated in full before the
flight) is not paced: its samples wait in the writer and go out in step with the flight's
time. The run's loop hands its samples over in blocks (a flight: one block per simulated
second); before a block goes to the writer, the run waits until the block's first sample is
due, so the simulation never runs more than one block ahead of the clock. The writer (a
:class:`Timeline`) then writes each sample when it is due, so the view moves sample by
sample, not a second at a time. The file gets the same samples, events and records at the
same log times as without ``--live`` (plus a scene published again when a client subscribes
to ``/scene`` during the run); only the wall time changes.

A client that falls behind loses messages (the server drops the oldest beyond its backlog
for that client); neither the run nor the file waits for it. The server does not replay
history: when a client subscribes to ``/scene``, the writer publishes the whole scene again
(workspace, vehicles, the paths so far); after the run it keeps serving until Ctrl-C and
publishes the scene, the paths, the transforms and the last message of every channel every
:data:`REPUBLISH_PERIOD_S`, so a client that connects late still sees the run.
"""

from __future__ import annotations

import atexit
import heapq
import ipaddress
import math
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from itertools import count
from typing import Any

import foxglove
from foxglove.websocket import ChannelView, Client, ServerListener, WebSocketServer

import nav

DEFAULT_PORT = 8765
REPUBLISH_PERIOD_S = 2.0
"""Wall seconds between two publications of the scene after the run has ended."""

Row = tuple[float, Any]  # (t, sample row)


class LiveError(nav.InputError):
    """Bad live options, or the server cannot listen; ``str(err)`` is one line."""


@dataclass(frozen=True)
class LiveOptions:
    """How to serve a run live.

    Attributes
    ----------
    host : the address the server listens on (``127.0.0.1``: this machine only).
    port : its TCP port (0: any free port, printed at start).
    speed : simulated seconds per wall-clock second (0: as fast as possible, no pacing).
    """

    host: str = "127.0.0.1"
    port: int = DEFAULT_PORT
    speed: float = 1.0

    def __post_init__(self) -> None:
        if not 0 <= self.port <= 65535:
            raise LiveError(f"--port: must be in 0..65535, got {self.port}")
        if not (math.isfinite(self.speed) and self.speed >= 0):
            raise LiveError(f"--speed: must be a finite number >= 0, got {self.speed}")
        if not self.host:
            raise LiveError("--host: empty")

    @property
    def paced(self) -> bool:
        """True when the run is paced (``speed > 0``)."""
        return self.speed > 0


def url(host: str, port: int) -> str:
    """The WebSocket URL a Foxglove client opens (IPv6 addresses in brackets)."""
    try:
        if ipaddress.ip_address(host).version == 6:
            host = f"[{host}]"
    except ValueError:  # a host name
        pass
    return f"ws://{host}:{port}"


class Subscriptions(ServerListener):
    """A ``foxglove.websocket.ServerListener`` noting the topics clients subscribe to (called
    from the server's thread; :meth:`take` hands them to the writer's thread)."""

    def __init__(self) -> None:
        self._topics: set[str] = set()
        self._lock = threading.Lock()

    def on_subscribe(self, client: Client, channel: ChannelView) -> None:
        with self._lock:
            self._topics.add(channel.topic)

    def take(self) -> set[str]:
        """The topics subscribed to since the last call."""
        with self._lock:
            topics, self._topics = self._topics, set()
        return topics


def start_server(
    context: foxglove.Context, options: LiveOptions
) -> tuple[WebSocketServer, Subscriptions]:
    """A Foxglove WebSocket server on ``context`` (the run log's). Raises :class:`LiveError`
    (one line) when it cannot listen, e.g. the port is taken.

    No ``Time`` capability: a client's clock then follows the log times of the messages,
    which are the run's simulation times (a server time broadcast less often than every
    sample would make the view jump)."""
    listener = Subscriptions()
    try:
        server = foxglove.start_server(
            name="dnfsim",
            host=options.host,
            port=options.port,
            server_listener=listener,
            context=context,
        )
    except Exception as err:  # the SDK raises its own error types (e.g. address in use)
        where = url(options.host, options.port)
        detail = " ".join(str(err).split())
        raise LiveError(f"--live: cannot listen on {where}: {detail}") from None
    return server, listener


class Clock:
    """Simulation time against the wall clock at ``speed`` x real time.

    :meth:`start` sets the origin at the first sample of the paced model; before that,
    :meth:`now` is ``-inf`` (nothing is due). Uses ``time.monotonic`` (one clock for every
    process of the machine).
    """

    def __init__(self, speed: float) -> None:
        if not speed > 0:
            raise ValueError(f"speed must be > 0, got {speed}")
        self.speed = speed
        self.origin: float | None = None  # monotonic time of simulation time 0

    def start(self, t: float) -> None:
        """Start the clock now at simulation time ``t`` (no effect once started)."""
        if self.origin is None:
            self.origin = time.monotonic() - t / self.speed

    def due(self, t: float) -> float:
        """The monotonic time at which simulation time ``t`` is due (clock started)."""
        assert self.origin is not None
        return self.origin + t / self.speed

    def now(self) -> float:
        """The simulation time reached (``-inf`` before :meth:`start`)."""
        if self.origin is None:
            return -math.inf
        return (time.monotonic() - self.origin) * self.speed

    def wait(self, t: float) -> None:
        """Start the clock at ``t`` if it is not running, else sleep until ``t`` is due."""
        if self.origin is None:
            self.start(t)
            return
        delay = self.due(t) - time.monotonic()
        if delay > 0:
            time.sleep(delay)


class _Rows:
    """A queued block of samples: an iterator of ``(t, row)`` with its next item at hand."""

    __slots__ = ("head", "rows", "write")

    def __init__(self, rows: Iterator[Row], write: Callable[[Iterable[Row]], None]):
        self.rows, self.write = rows, write
        self.head: Row | None = next(rows, None)

    def due(self, now: float) -> Iterator[Row]:
        """The samples due at simulation time ``now``, consumed as they are yielded."""
        while self.head is not None and self.head[0] <= now:
            yield self.head
            self.head = next(self.rows, None)


class Timeline:
    """The writer's queue of samples and records, written when the :class:`Clock` says so.

    Each model has its own queue (blocks of samples and calls such as its end record), kept
    in order; timed calls (events) wait until their time. Samples of a model that is not a
    twin start the clock. :meth:`pump` writes everything due and returns when the next
    item is due; :meth:`hurry` makes everything due at once (Ctrl-C, errors).
    """

    def __init__(self, clock: Clock, twins: Iterable[str] = ()) -> None:
        self.clock = clock
        self.twins = frozenset(twins)
        self._models: dict[str, deque[_Rows | Callable[[], None]]] = {}
        self._timed: list[tuple[float, int, Callable[[], None]]] = []
        self._order = count()
        self._hurry = False

    def rows(self, model: str, rows: Iterator[Row], write: Callable[[Iterable[Row]], None]) -> None:
        """Queue a block of ``model``'s samples, written with ``write(due rows)``."""
        block = _Rows(rows, write)
        if block.head is None:
            return
        if model not in self.twins:
            self.clock.start(block.head[0])
        self._models.setdefault(model, deque()).append(block)

    def call(self, model: str, fn: Callable[[], None]) -> None:
        """Queue ``fn()`` after the samples of ``model`` queued so far."""
        self._models.setdefault(model, deque()).append(fn)

    def at(self, t: float, fn: Callable[[], None]) -> None:
        """Call ``fn()`` when simulation time ``t`` is due."""
        heapq.heappush(self._timed, (t, next(self._order), fn))

    def hurry(self) -> None:
        """Make everything due now, whatever the clock."""
        self._hurry = True

    def start_if_idle(self) -> None:
        """Start the clock at the earliest queued sample if no paced model started it (a
        run whose only samples are a twin's)."""
        heads = [q[0].head[0] for q in self._models.values() if q and isinstance(q[0], _Rows)]
        if heads:
            self.clock.start(min(heads))

    @property
    def pending(self) -> bool:
        """True while anything waits."""
        return bool(self._timed) or any(self._models.values())

    def pump(self) -> float | None:
        """Write what is due; returns the monotonic time the next item is due (``None``:
        nothing waits, or the clock has not started)."""
        now = math.inf if self._hurry else self.clock.now()
        for queue in self._models.values():
            while queue:
                head = queue[0]
                if isinstance(head, _Rows):
                    head.write(head.due(now))
                    if head.head is not None:
                        break
                else:
                    head()
                queue.popleft()
        while self._timed and self._timed[0][0] <= now:
            heapq.heappop(self._timed)[2]()
        if self.clock.origin is None or self._hurry:
            return None
        heads = [q[0].head[0] for q in self._models.values() if q and isinstance(q[0], _Rows)]
        heads += [self._timed[0][0]] if self._timed else []
        return self.clock.due(min(heads)) if heads else None


# --- after the run: keep serving until Ctrl-C ---------------------------------------------

_lingering: list[tuple[str, Callable[[], None]]] = []


def linger(where: str, stop: Callable[[], None]) -> None:
    """Register a live server that keeps serving a finished run (``stop()`` ends it; at
    the latest at interpreter exit)."""
    if not _lingering:  # registered now, after multiprocessing's own exit handler, so that
        # it runs before that one joins the (still serving) writer process
        atexit.register(stop_lingering)
    _lingering.append((where, stop))


def stop_lingering() -> None:
    """Stop every registered server."""
    atexit.unregister(stop_lingering)
    while _lingering:
        _lingering.pop()[1]()


def serve_until_interrupted() -> bool:
    """Keep the live servers of finished runs serving until Ctrl-C; ``False`` if none.

    Prints where they serve, waits, stops them on Ctrl-C (SIGINT) and returns ``True``.
    """
    if not _lingering:
        return False
    where = ", ".join(w for w, _ in _lingering)
    try:  # the line inside: a Ctrl-C right after it is printed (a user, a test that waits
        # for it) is the stop it asks for, not an interrupted run (exit 130: seen in CI)
        print(f"live view: the run has ended; still serving it on {where} (Ctrl-C to stop)",
              flush=True)  # fmt: skip
        while True:  # not signal.pause(): a SIGINT landing between Python's last check of
            # its signals and the pause() call would be lost, and the run hang (seen in CI);
            # a sleep the signal cuts short, or at worst ends, lets Python raise it
            time.sleep(0.5)
    except KeyboardInterrupt:
        pass
    finally:
        stop_lingering()
    return True
