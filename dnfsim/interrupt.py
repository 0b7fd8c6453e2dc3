"""Ctrl-C held back to checkpoints while library code that cannot take it runs, and told
apart from the errors it causes.

Python raises ``KeyboardInterrupt`` between any two bytecodes, inside a library's code too,
and a library may not survive it. Of 300 runs sent a Ctrl-C while they drew their figures
(2.3-3.6 s after their start, here), 4 went wrong: matplotlib imports its 3D axes lazily
under ``except Exception``, the interrupt was lost in that import and the run failed on the
next figure (``'3d' is not a valid value for projection``, exit 1); two aborted in the
interpreter's finalization (``Fatal Python error: PyThreadState_Get``); in one the interrupt
vanished and a live run served on, deaf to the Ctrl-C already pressed. Before that, the
renderer's cleanup had raised ``AttributeError`` as the interrupt passed through it.

Inside :func:`held`, a Ctrl-C (SIGINT) is only recorded; :func:`checkpoint` raises it where
it is safe (between two figures: :func:`dnfsim.plots.common.save` calls it), and leaving the
block raises it if no checkpoint did. A figure takes well under a second: the wait is short.
With the figures held, the same 300 runs all ended as they should. :func:`interrupted` tells
a Ctrl-C, or an error raised while one unwinds, from a crash.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from typing import Any

_requested: list[bool] = []  # one entry while a held() block runs: a Ctrl-C came in it


@contextlib.contextmanager
def held() -> Iterator[None]:
    """A block in which Ctrl-C waits for :func:`checkpoint` (or the block's end).

    Only in the main thread with Python's own SIGINT handler installed (elsewhere, e.g. in
    a batch worker that ignores SIGINT, the block changes nothing)."""
    if (
        threading.current_thread() is not threading.main_thread()
        or signal.getsignal(signal.SIGINT) is not signal.default_int_handler
    ):
        yield
        return

    def record(signum: int, frame: Any) -> None:
        _requested[-1] = True

    _requested.append(False)
    previous = signal.signal(signal.SIGINT, record)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        requested = _requested.pop()
    if requested:
        raise KeyboardInterrupt


def checkpoint() -> None:
    """Raise the Ctrl-C a :func:`held` block has recorded, if any (a no-op outside one)."""
    if _requested and _requested[-1]:
        raise KeyboardInterrupt


def interrupted(err: BaseException) -> bool:
    """True when ``err`` is a Ctrl-C or was raised while one was being handled: a library's
    cleanup that fails as the ``KeyboardInterrupt`` passes through it (matplotlib's renderer,
    interrupted while drawing a figure, raised ``AttributeError: 'RendererAgg' object has
    no attribute 'draw_path'`` from its ``finally``) is the interruption, not a crash."""
    seen: set[int] = set()
    cause: BaseException | None = err
    while cause is not None and id(cause) not in seen:
        if isinstance(cause, KeyboardInterrupt):
            return True
        seen.add(id(cause))
        cause = cause.__cause__ or cause.__context__
    return False
