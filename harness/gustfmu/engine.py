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

import atexit
import logging
import os
import shutil
import tempfile
import threading
from collections import OrderedDict
from collections.abc import Callable, Iterator, Sequence
from contextlib import ExitStack, contextmanager
from typing import Any

from .fmu_run import FmuSession

__all__ = ["ENGINE_DEFAULTS", "check_engine", "dask_client", "dashboard_address", "submit", "as_finished", "worker_session"]

#: Sessions a worker process keeps open (native FMUs are one per configuration; the
#: least recently used one is closed beyond this), and how long a scheduler address
#: is tried before giving up [s].
ENGINE_DEFAULTS: dict[str, float] = {"sessions_per_worker": 4, "connect_timeout": 10.0}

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


def check_engine(scheduler: str | None, workers: int | None) -> None:
    """:func:`dask_client`'s argument checks, for a caller to make before anything runs.

    Raises
    ------
    ValueError
        For ``workers`` < 1, or ``workers`` with ``scheduler``.
    """
    if workers is not None and workers < 1:
        raise ValueError(f"`workers` = {workers!r} must be >= 1")
    if scheduler is not None and workers is not None:
        raise ValueError("`workers` goes with the local cluster; a cluster given by `scheduler` has its own workers")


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
            cluster = LocalCluster(n_workers=0, threads_per_worker=1, processes=True,
                                   dashboard_address="127.0.0.1:0", env={"TMPDIR": temp_root, **_WORKER_ENV},
                                   silence_logs=logging.ERROR)
            # The scheduler runs in this process and hooks a diagnosis into every garbage
            # collection; an interrupt that lands in that hook is "ignored" by Python (measured:
            # a SIGTERM lost in 3 of 3 paper jobs that drew figures beside their workers).
            disable_gc_diagnosis()
            client = Client(cluster)
        else:
            try:
                client = Client(scheduler, timeout=ENGINE_DEFAULTS["connect_timeout"])
            except (OSError, TimeoutError) as exc:
                raise ValueError(f"`scheduler` = {scheduler!r}: no Dask scheduler answers there ({exc})") from None
        try:
            if cluster is not None:
                count = workers or os.cpu_count() or 1
                cluster.scale(count)
                client.wait_for_workers(count)
            yield client
        except BaseException:
            failed = True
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
