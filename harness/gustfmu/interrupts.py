"""SIGINT and SIGTERM held back while an FMU (or a folder's renames) must not be interrupted.

Python runs its signal handlers in the main thread, between two bytecodes of whatever
Python code runs there. A pythonfmu FMU runs its slave in the host's own interpreter, in
the thread that calls it: a Ctrl-C during ``fmi2DoStep`` raised ``KeyboardInterrupt``
inside the slave's ``do_step``, which pythonfmu turns into ``fmi2Fatal`` (and freeing an
instance after that is a use after free: some runs segfaulted).

:class:`signals_deferred` swaps the handlers of SIGINT and SIGTERM for one that only notes
the signal, so that no exception is raised inside any FMI call. The host asks
:func:`deliver_pending` between two calls (between steps): a noted signal is handed to the
handlers that were there before (``KeyboardInterrupt`` for SIGINT, the command line's
``Terminated`` for SIGTERM) at that point, from the host's own code. A signal that no
such point meets is delivered when the outermost block ends. Blocks nest; outside the main
thread (a Dask worker's task thread, where Python never runs a handler) they do nothing.
"""

from __future__ import annotations

import _signal  # signal's C functions: its wrappers convert to enums, 14 us a call (measured) against 0.6
import functools
import signal
import threading
from collections.abc import Callable
from types import FrameType, TracebackType
from typing import Any, TypeVar

__all__ = ["signals_deferred", "deferring", "deliver_pending", "pending"]

_SIGNALS = (int(signal.SIGINT), int(signal.SIGTERM))

#: The signals noted while deferred, not yet delivered (a loop may test it: an empty list is false).
pending: list[int] = []
_kept: dict[int, object] = {}  # the handlers in place before the outermost block, while it runs
_depth = 0


def _note(signum: int, _frame: FrameType | None) -> None:
    pending.append(signum)


def _install() -> None:
    _kept.update({s: _signal.signal(s, _note) for s in _SIGNALS})


def _restore() -> None:
    for s, handler in _kept.items():
        _signal.signal(s, handler)
    _kept.clear()


def _raise_noted() -> None:
    """Hand the first noted signal to the handlers restored just before (they raise, or end the process)."""
    signum = pending[0]
    pending.clear()
    signal.raise_signal(signum)


class signals_deferred:  # noqa: N801 (used as a function: ``with signals_deferred():``)
    """A block in which SIGINT and SIGTERM are noted, not handled (module notes).

    Examples
    --------
    >>> with signals_deferred():
    ...     for k in range(3):
    ...         pass  # one FMI call
    ...         deliver_pending()  # a Ctrl-C raises KeyboardInterrupt here
    """

    __slots__ = ("_active",)

    def __enter__(self) -> None:
        global _depth
        self._active = threading.current_thread() is threading.main_thread()
        if self._active:
            if _depth == 0:
                _install()
            _depth += 1

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None,
                 traceback: TracebackType | None) -> None:
        global _depth
        if not self._active:
            return
        _depth -= 1
        if _depth == 0:
            _restore()
            if pending:
                _raise_noted()


def deliver_pending() -> None:
    """Deliver a signal noted in the current :class:`signals_deferred` block now, if there is one.

    Call it where the work may stop (between two FMI calls). The handlers that were in place
    before the block take it, as if it had come at this point; when they return (a signal
    ignored), the block goes on deferring.
    """
    if pending and _depth:
        _restore()
        try:
            _raise_noted()
        finally:
            _install()


_Function = TypeVar("_Function", bound=Callable[..., Any])


def deferring(function: _Function) -> _Function:
    """``function`` run inside a :class:`signals_deferred` block (a method that calls into an FMU)."""
    @functools.wraps(function)
    def call(*args: Any, **kwargs: Any) -> Any:
        with signals_deferred():
            return function(*args, **kwargs)

    return call  # type: ignore[return-value]
