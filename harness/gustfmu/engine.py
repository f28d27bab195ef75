"""The one engine of the many-task jobs (``gustfmu paper``, ``gustfmu sweep``): Dask distributed.

:func:`dask_client` gives a Dask client: on a local cluster of worker processes by
default (one thread each), or on a running cluster by its scheduler's address.
:func:`submit` makes one task per item, :func:`as_finished` yields them as they finish. On a
worker, :func:`worker_session` keeps the FMU sessions of that process.

* **One FMU per worker process, never threads.** A pythonfmu FMU shares the process's
  interpreter, so a worker's FMU work is serialised by a process-wide lock (a worker
  started with several threads stays correct, only not faster).
* **One BLAS thread per worker.** Dask's nanny starts its worker processes with
  ``OPENBLAS_NUM_THREADS=1`` (and OMP, MKL); measured on 2 cores, two paper-job workers
  with OpenBLAS's default of one thread per core took 29 s of wall time and 53 s of CPU,
  with one thread each 18 s and 31 s: their small matrices gained nothing from threads,
  and their spinning threads took the other worker's core.
* **Nobody else's.** The local cluster talks TLS with a certificate made for the run
  (``Security.temporary()``, in memory only): another user of the machine cannot connect to
  its scheduler or workers, which would let them run code there. A cluster given by
  ``scheduler`` is the user's own; its security is theirs (README).
* **Nothing left behind.** A local cluster's workers unzip their FMUs into the run's
  own temp folder (``TMPDIR`` of the workers; Dask's scratch space too), removed when
  the client is closed; an
  error or an interrupt kills the local workers at once (their tasks are lost, not
  waited for), those still starting included, and waits for them before the temp folder
  goes. Workers close their sessions when they exit.
* **The GIL.** A pythonfmu FMU releases and takes back the GIL at every FMI call, and the
  worker's event-loop thread then competes for it: a sweep case cost 1.4-1.5 s in a plain
  process and about 2.1 s on a one-worker cluster (measured). The workers' profiler, one of
  the loop's users, is off (:data:`_WORKER_ENV`).
* **Resilience is Dask's.** A task whose worker dies is run again elsewhere, so every
  task must be safe to run twice: here they are pure functions of their arguments.
"""

from __future__ import annotations

import asyncio
import atexit
import itertools
import logging
import os
import shutil
import tempfile
import threading
import warnings
from collections import OrderedDict
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import ExitStack, contextmanager
from typing import Any

from gustfmu_physics.parameters import check_limit

from .fmu_run import FmuSession

__all__ = ["ENGINE_DEFAULTS", "check_engine", "dask_client", "dashboard_address", "submit", "as_finished",
           "map_as_finished", "exception_line", "worker_session"]

#: Sessions a worker process keeps open (native FMUs are one per configuration; the
#: least recently used one is closed beyond this); how long a scheduler address is tried,
#: its Dask handshake included, before giving up [s]; and the tasks :func:`map_as_finished`
#: keeps submitted per worker (the others wait in this process, not in the scheduler).
ENGINE_DEFAULTS: dict[str, float] = {"sessions_per_worker": 4, "connect_timeout": 10.0, "tasks_per_worker": 2}

#: The local workers' settings: no statistical profiler. It samples the task thread every
#: 10 ms from the worker's event loop, and a pythonfmu FMU hands the GIL over at every FMI
#: call, so the loop thread takes it at once: a paper job took 20.7-22.3 s with it, 19.9 s
#: without (2 cores), a one-worker sweep 7 % less.
_WORKER_ENV = {"DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED": "False"}

_SESSIONS: OrderedDict[tuple[str, tuple[str, ...]], FmuSession] = OrderedDict()
_LOCK = threading.Lock()


def _close_sessions() -> None:
    while _SESSIONS:
        _SESSIONS.popitem(last=False)[1].close()


@contextmanager
def worker_session(fmu: str, outputs: tuple[str, ...]) -> Iterator[FmuSession]:
    """This process's session of ``fmu`` recording ``outputs``, held alone while the block runs.

    Parameters
    ----------
    fmu : str
        The FMU file, readable where the task runs.
    outputs : tuple of str
        The outputs to record.
    """
    with _LOCK:
        key = (str(fmu), tuple(outputs))
        if key not in _SESSIONS:
            if not _SESSIONS:
                atexit.register(_close_sessions)
            _SESSIONS[key] = FmuSession(fmu, outputs=outputs)
            while len(_SESSIONS) > ENGINE_DEFAULTS["sessions_per_worker"]:
                _SESSIONS.popitem(last=False)[1].close()
        _SESSIONS.move_to_end(key)
        yield _SESSIONS[key]


#: The name Dask's nanny gives the worker processes it starts (``distributed.nanny``).
_WORKER_PROCESS = "Dask Worker process (from Nanny)"


def _worker_processes() -> set[Any]:
    """The live Dask worker processes that nannies of this process started (its children)."""
    import multiprocessing

    return {p for p in multiprocessing.active_children() if p.name == _WORKER_PROCESS}


def _kill_local_workers(cluster: Any | None, earlier: set[Any]) -> None:
    """SIGKILL the worker processes of a local cluster and wait for them to end.

    An interrupt does not wait for their tasks. The nannies the cluster lists are told first
    that it is closing, or they would start new workers. A worker whose nanny is still
    starting is not in ``cluster.workers`` yet (under load that can be the first ten
    seconds or more), so the processes are found as this process's children by the name
    Dask gives them, but for the ``earlier`` ones (another cluster's): one left alive
    created its ``dask-scratch-space/worker-*.dirlock`` in the run's temp folder while that
    was being removed (the leftover a loaded machine showed after an interrupted paper job).
    """
    for nanny in list(cluster.workers.values()) if cluster is not None else ():
        nanny.close_gracefully(reason="gustfmu: interrupted")
    workers = _worker_processes() - earlier
    for process in workers:
        process.kill()
    for process in workers:
        process.join(timeout=5)


@contextmanager
def _quiet_logger(name: str) -> Iterator[None]:
    """Only CRITICAL messages of the logger ``name`` while the block runs."""
    logger = logging.getLogger(name)
    level = logger.level
    logger.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        logger.setLevel(level)


def exception_line(exc: BaseException) -> str:
    """The first line of ``exc``'s message, or its type's name if it has none (a one-line report)."""
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def _probe_scheduler(address: str) -> None:
    """Connect to ``address`` and make Dask's handshake, all within ``connect_timeout``.

    Dask's own connect times out the TCP connection only: a server that accepts and then
    says nothing (an HTTP server waits for a request) holds the handshake forever, and one
    that answers in its own protocol is read as a frame of exabytes (a MemoryError).

    Raises
    ------
    ValueError
        One line naming ``address``: nothing answers, or what answers is not Dask.
    """
    from distributed.comm import connect
    from distributed.security import Security

    timeout = ENGINE_DEFAULTS["connect_timeout"]

    async def handshake() -> None:
        comm = await connect(address, timeout=timeout, **Security().get_connection_args("client"))
        await comm.close()

    try:
        asyncio.run(asyncio.wait_for(handshake(), timeout))
    except (TimeoutError, asyncio.TimeoutError):
        raise ValueError(f"`scheduler` = {address!r}: no Dask scheduler answers there (no Dask handshake "
                         f"within {timeout:g} s)") from None
    except (OSError, ValueError) as exc:  # refused, unreachable, closed by the other end; a bad address
        raise ValueError(f"`scheduler` = {address!r}: no Dask scheduler answers there ({exception_line(exc)})") from None
    except Exception:  # its answer is read as a frame of exabytes (a MemoryError), or is no frame at all
        raise ValueError(f"`scheduler` = {address!r}: what answers there does not speak Dask's protocol "
                         "(not a Dask scheduler)") from None


def check_engine(scheduler: str | None, workers: int | None) -> None:
    """:func:`dask_client`'s argument checks, for a caller to make before anything runs.

    Raises
    ------
    ValueError
        For ``workers`` outside ``ANALYSIS_LIMITS["workers"]``, or ``workers`` with ``scheduler``.

    Warns
    -----
    UserWarning
        For a local cluster of more workers than the cores this process may use.
    """
    if workers is not None:
        check_limit("workers", workers, "workers")
    if scheduler is not None and workers is not None:
        raise ValueError("`workers` goes with the local cluster; a cluster given by `scheduler` has its own workers")
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    if scheduler is None and workers is not None and workers > cores:
        warnings.warn(f"`workers` = {workers} is more than the {cores} cores this process may use: the workers "
                      "share them: the run is no faster, and each case slower", stacklevel=3)


@contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None) -> Iterator[Any]:
    """A Dask client on a local cluster (default) or on the cluster of ``scheduler``.

    Parameters
    ----------
    scheduler : str, optional
        A running scheduler's address, ``tcp://HOST:PORT``. Default: a local cluster.
    workers : int, optional
        Worker processes of the local cluster, one thread each (default: all cores).
        Not allowed with ``scheduler`` (that cluster has its own).

    Raises
    ------
    ValueError
        See :func:`check_engine`; or a scheduler that does not answer within
        :data:`ENGINE_DEFAULTS` ``["connect_timeout"]``.
    """
    import dask
    from distributed import Client, LocalCluster
    from distributed.gc import disable_gc_diagnosis
    from distributed.security import Security

    check_engine(scheduler, workers)
    temp_root = tempfile.mkdtemp(prefix="gustfmu_run_")
    earlier = _worker_processes()
    stack = ExitStack()
    cluster = None
    failed = False
    try:
        stack.enter_context(dask.config.set({"temporary-directory": temp_root}))  # the scheduler's scratch space
        if scheduler is None:
            # no workers yet: the cluster object exists before any worker process does, so that
            # an interrupt while they start finds it to close (else Dask closes it at exit,
            # after the temp folder is gone, and leaves its lock files there)
            # TLS with a certificate made for this run: another user of this machine can neither
            # connect to the scheduler nor to the workers (who can, can run code in them)
            cluster = LocalCluster(n_workers=0, threads_per_worker=1, processes=True, security=Security.temporary(),
                                   dashboard_address="127.0.0.1:0", env={"TMPDIR": temp_root, **_WORKER_ENV},
                                   silence_logs=logging.ERROR)
            # The scheduler runs in this process and hooks a diagnosis into every garbage
            # collection; an interrupt that lands in that hook is "ignored" by Python (measured:
            # a SIGTERM lost in 3 of 3 paper jobs that drew figures beside their workers).
            disable_gc_diagnosis()
            client = Client(cluster)
        else:
            _probe_scheduler(scheduler)
            try:
                client = Client(scheduler, timeout=ENGINE_DEFAULTS["connect_timeout"])
            except Exception as exc:  # a Dask server that is not a scheduler (a worker's address)
                raise ValueError(f"`scheduler` = {scheduler!r}: no Dask scheduler answers there "
                                 f"({exception_line(exc)})") from None
        try:
            if cluster is not None:
                count = workers or os.cpu_count() or 1
                cluster.scale(count)
                client.wait_for_workers(count)
            yield client
        except BaseException:
            failed = True
            # the scheduler's complaints about the tasks cut short ("Couldn't gather keys") are not news,
            # nor, from the event loop, the tracebacks of the workers whose start an interrupt cut short
            stack.enter_context(_quiet_logger("distributed"))
            # (those come from callbacks the event loop runs as the process ends: quiet from now on)
            logging.getLogger("tornado.application").setLevel(logging.CRITICAL)
            if cluster is not None:
                _kill_local_workers(cluster, earlier)
            raise
        finally:
            client.close(timeout=5)
    finally:
        try:
            if cluster is not None:
                cluster.close(timeout=5)
        except Exception:
            if not failed:  # after an interrupt, Dask's own races in closing (a worker still registering) are not news
                raise
        finally:
            if cluster is not None:
                _kill_local_workers(None, earlier)  # any left (a close that timed out): none may write in temp_root now
            stack.close()
            shutil.rmtree(temp_root, ignore_errors=True)


def dashboard_address(client: Any) -> str | None:
    """The cluster's dashboard, if its scheduler runs one (it needs bokeh), else None."""
    if "dashboard" not in client.scheduler_info().get("services", {}):
        return None
    try:
        import bokeh  # noqa: F401 (the dashboard's pages need it)
    except ImportError:
        return None
    return client.dashboard_link


def submit(client: Any, function: Callable[..., Any], items: Sequence[tuple[Any, ...]]) -> list[Any]:
    """``function(*item)`` for every item, as Dask futures in the items' order (Dask starts the
    first ones first). Every task is run anew (``pure=False``): equal arguments are two tasks."""
    return [client.submit(function, *item, pure=False) for item in items]


def as_finished(futures: Sequence[Any]) -> Iterator[tuple[int, Any]]:
    """``(index, future)`` of each of ``futures`` as it finishes; a finished future holds a
    result, or the task's exception (``future.result()`` raises it)."""
    from distributed import as_completed

    index = {future.key: i for i, future in enumerate(futures)}
    for future in as_completed(futures):
        yield index[future.key], future


def map_as_finished(client: Any, function: Callable[..., Any], items: Iterable[tuple[Any, ...]]) -> Iterator[tuple[int, Any]]:
    """``(index, future)`` of ``function(*item)`` for every item, as each finishes, with a bounded
    number of tasks submitted at a time.

    Only ``tasks_per_worker`` (:data:`ENGINE_DEFAULTS`) times the cluster's workers are
    submitted at first, and one more as each finishes, in the items' order: the work of
    submitting is spread over the run, the first results come at once whatever the number
    of items, and an interrupt cancels a few tasks, not all of them. ``items`` is read
    lazily. A finished future holds a result or the task's exception.
    """
    from distributed import as_completed

    workers = max(1, len(client.scheduler_info()["workers"]))
    source = enumerate(items)
    index: dict[str, int] = {}
    pending = as_completed()

    def submit_next(count: int) -> None:
        for i, item in itertools.islice(source, count):
            future = client.submit(function, *item, pure=False)
            index[future.key] = i
            pending.add(future)

    submit_next(int(ENGINE_DEFAULTS["tasks_per_worker"] * workers))
    for future in pending:
        submit_next(1)  # before the caller handles this one: the workers are never short of work
        yield index.pop(future.key), future
