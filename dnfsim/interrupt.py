"""Ctrl-C held back to checkpoints while library code that cannot take it runs.

Python raises ``KeyboardInterrupt`` between any two bytecodes, inside a library's code too,
and a library may not survive it. Seen while a run drew its figures: matplotlib imports its
3D axes lazily under ``except Exception``, an interrupt inside that import was lost in it and
the run failed on the next figure (``'3d' is not a valid value for projection``, exit 1); its
renderer's cleanup raised ``AttributeError`` as the interrupt passed through; in about one
run in a hundred the interrupt vanished and a live run served on, deaf to the Ctrl-C the
user had already pressed.

Inside :func:`held`, a Ctrl-C (SIGINT) is only recorded; :func:`checkpoint` raises it where
it is safe (between two figures: :func:`dnfsim.plots.common.save` calls it), and leaving the
block raises it if no checkpoint did. A figure takes well under a second: the wait is short.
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
        _requested[-1] = False
        raise KeyboardInterrupt
