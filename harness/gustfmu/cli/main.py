"""``main``: parse, run the command's group module (imported then), and turn errors into exit statuses."""

from __future__ import annotations

import contextlib
import gc
import importlib
import os
import signal
import sys
import threading
import warnings
from collections.abc import Sequence
from typing import Any, NoReturn

from .common import UsageError
from .parser import build_parser

__all__ = ["main", "Terminated"]


#: The variables by which a user chooses BLAS threads; read before this module sets any.
_BLAS_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
_USER_CHOSE_BLAS_THREADS = any(name in os.environ for name in _BLAS_VARIABLES)


def _one_blas_thread() -> contextlib.AbstractContextManager:
    """One BLAS thread for the command and for the processes it starts (Dask's workers), unless the user
    chose (one of :data:`_BLAS_VARIABLES` set).

    The project's matrices are small (tens of states, Hankel matrices of a thousand rows), where BLAS
    threads only cost, and on a shared machine they cost much: on a 2-core machine at a load of 4, the
    thin SVD of a 1000 x 100 matrix took 1.75 s with OpenBLAS's two threads and 8 ms with one, and
    `gustfmu loads --fmu native` at the paper's point 12.0 s against 9.1 s.
    """
    if _USER_CHOSE_BLAS_THREADS:
        return contextlib.nullcontext()
    os.environ["OPENBLAS_NUM_THREADS"] = "1"  # inherited by the processes it starts
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=1, user_api="blas")


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:  # noqa: ANN001 (warnings' API)
    print(f"gustfmu: warning: {message}", file=sys.stderr)


class Terminated(BaseException):
    """SIGTERM: raised in the main thread, so that the work stops as after Ctrl-C (workers, staging).

    A BaseException, as KeyboardInterrupt is: library code's ``except Exception`` (matplotlib's,
    while the parent draws figures beside its workers) must not swallow it."""


def _terminate(signum: int, frame: Any) -> NoReturn:
    raise Terminated


def _stopped(message: str, status: int) -> int:
    """Say ``message`` and return ``status``, the garbage collector told first that the process ends.

    The work is undone by then (FMU instances freed, temp folders removed, workers killed);
    :func:`gc.freeze` spares Python's final collections a walk over every object numpy,
    scipy and the FMU left: a bare interpreter with those imports took 0.61 s to exit on a
    loaded 2-core machine, 0.13 s frozen.

    The empty ``exec`` keeps the status. CPython marks a ``KeyboardInterrupt`` that leaves the
    ``exec`` or ``eval`` of a string (``dataclasses`` and ``namedtuple`` build their methods so,
    at import) as unhandled even when it is caught, and a ``python -m`` run so marked ends by
    SIGINT (exit -2, not 130) whatever it returns: a Ctrl-C during the imports of ``sweep`` did
    in 12 of 105 tries. The next ``exec`` of a string clears the mark (CPython 3.8 and later).
    """
    print(message, file=sys.stderr)
    exec("")  # noqa: S102 (see above)
    gc.freeze()
    return status


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status.

    SIGINT and SIGTERM end it with 130 and 143 and one line, also when they come as it
    finishes (after its output, while it puts its handlers back: a traceback before).
    """
    try:
        return _run(argv)
    except KeyboardInterrupt:
        return _stopped("gustfmu: interrupted", 130)
    except Terminated:
        return _stopped("gustfmu: terminated", 143)


def _command(argv: Sequence[str] | None) -> int:
    """Parse ``argv`` and run its command: the function of its group's module, imported now."""
    args = build_parser().parse_args(argv)
    group, name = args.run
    return getattr(importlib.import_module(f"{__package__}.{group}"), name)(args)


def _failure(exc: Exception) -> int | None:
    """The exit status of an FMU's failure or a failed self-check (said in one line), None for anything else.

    Their classes are imported here: ``gustfmu --help`` loads no fmpy."""
    from fmpy.fmi1 import FMICallException

    from ..fmu_run import FmuSimulationError, SelfCheckError

    if isinstance(exc, (FmuSimulationError, FMICallException)):  # fmpy's: an FMI call the FMU answered with an error
        print(f"gustfmu: the FMU failed: {exc}", file=sys.stderr)
        return 1
    if isinstance(exc, SelfCheckError):  # an identity the result rests on failed through the FMU
        print(f"gustfmu: {exc}", file=sys.stderr)
        return 1
    return None


def _run(argv: Sequence[str] | None) -> int:
    """:func:`main` but for its handling of interrupts."""
    shown, warnings.showwarning = warnings.showwarning, _show_warning  # the FMU's warnings, one line each
    previous = signal.signal(signal.SIGTERM, _terminate) if threading.current_thread() is threading.main_thread() else None
    try:
        with _one_blas_thread():
            return _command(argv)
    except (UsageError, ValueError) as exc:
        print(f"gustfmu: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader closed the pipe (`gustfmu ... | head`): stop quietly
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # no second error when Python flushes stdout at exit
        return 141
    except Exception as exc:
        status = _failure(exc)
        if status is None:
            raise
        return status
    finally:
        warnings.showwarning = shown
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
