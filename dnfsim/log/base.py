"""What both log writers (:class:`~dnfsim.log.writer.RunLog` and
:class:`~dnfsim.log.proc.BackgroundRunLog`) share: Ctrl-C deferred while a record is being
written, the ``with`` block that closes the file, the twins of a run."""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from types import TracebackType
from typing import Any

from dnfsim.interrupt import interrupted


def default_twins(aircraft_profile: str | None) -> tuple[str, ...]:
    """The twins of a run: the kinematic model beside a flight (a run with an aircraft
    profile), none in a kinematic run."""
    return ("kinematic",) if aircraft_profile is not None else ()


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
        elif exc is not None and interrupted(exc):  # a Ctrl-C (or an error raised by it)
            self.close("interrupted")
        else:
            self.close("error")
