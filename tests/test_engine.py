"""The engine of the many-task jobs (gustfmu.engine): its argument checks, its scheduler probe, the
bounded submission of tasks, the local cluster's TLS and one-line reports of exceptions."""

from __future__ import annotations

import re
import socket

import pytest

from gustfmu.cli import main
from gustfmu.engine import check_engine, exception_line


@pytest.mark.parametrize("scheduler, workers, message", [
    (None, 0, "`workers` = 0 is out of range: it must be in [1, 64]"),
    (None, -3, "`workers` = -3 is out of range: it must be in [1, 64]"),
    ("tcp://127.0.0.1:9", 2,
     "`workers` goes with the local cluster; a cluster given by `scheduler` has its own workers"),
])
def test_bad_worker_counts_are_refused_before_any_cluster(scheduler, workers, message, recwarn):
    """check_engine refuses a worker count below 1, or one given with a scheduler, and accepts the
    defaults without a warning."""
    with pytest.raises(ValueError, match="^" + re.escape(message)):
        check_engine(scheduler, workers)
    check_engine(None, None)
    check_engine(scheduler, None)
    check_engine(None, 1)
    assert not recwarn.list


def test_too_many_workers_warn(monkeypatch, recwarn):
    """A local cluster of more workers than cores is a warning, not an error."""
    import os

    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0})
    check_engine(None, 2)  # what the commands ask before any cluster starts (dask_client too)
    assert any("`workers` = 2 is more than the 1 cores" in str(w.message) for w in recwarn.list)


def test_an_exception_is_reported_by_its_first_line_or_its_type():
    assert exception_line(ValueError("  first line\nsecond line")) == "first line"
    assert exception_line(KeyboardInterrupt()) == "KeyboardInterrupt"
    assert exception_line(OSError("")) == "OSError"


class _Server:
    """A TCP server on 127.0.0.1 that is not Dask: it accepts and says nothing (``answer`` None),
    or answers the first bytes it reads with ``answer`` and closes."""

    def __init__(self, answer: bytes | None) -> None:
        import threading

        self.socket = socket.create_server(("127.0.0.1", 0))
        self.address = f"tcp://127.0.0.1:{self.socket.getsockname()[1]}"
        self.answer, self.held = answer, []
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self) -> None:
        while True:
            try:
                conn, _ = self.socket.accept()
            except OSError:  # closed
                return
            if self.answer is None:
                self.held.append(conn)
            else:
                conn.recv(100)
                conn.sendall(self.answer)
                conn.close()

    def close(self) -> None:
        self.socket.close()
        for conn in self.held:
            conn.close()


@pytest.mark.parametrize(
    "answer, message",
    [
        (None, "no Dask scheduler answers there (no Dask handshake within 1 s)"),  # hung forever before
        (b"HTTP/1.0 400 Bad Request\r\nContent-Type: text/html\r\n\r\n" + b"<html>bad request</html>" * 20,
         "what answers there does not speak Dask's protocol (not a Dask scheduler)"),  # an EiB MemoryError before
    ],
)
def test_a_scheduler_address_that_is_not_dask_is_one_line(tmp_path, capsys, monkeypatch, built_fmu, answer, message):
    from gustfmu.engine import ENGINE_DEFAULTS

    monkeypatch.setitem(ENGINE_DEFAULTS, "connect_timeout", 1.0)
    server = _Server(answer)
    try:
        cases = tmp_path / "cases.csv"
        cases.write_text("U\n20\n")
        code = main(["sweep", str(cases), "--out", str(tmp_path / "out"), "--fmu", str(built_fmu), "--scheduler",
                     server.address])
    finally:
        server.close()
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and f"`scheduler` = '{server.address}': {message}" in err, err
    assert not list((tmp_path / "out").glob("results.*"))


def _square(x: int) -> int:
    return x * x


def test_tasks_are_submitted_a_few_per_worker_at_a_time():
    """map_as_finished reads its items lazily: when the first result comes, only tasks_per_worker
    times the workers (and the one submitted for it) of 100,000 items have been read; every
    item's result comes back once, under its index."""
    from distributed import Client, LocalCluster

    from gustfmu.engine import ENGINE_DEFAULTS, map_as_finished

    read = []

    def items(count: int):
        for i in range(count):
            read.append(i)
            yield (i,)

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address="127.0.0.1:0") as cluster, \
            Client(cluster) as client:
        bound = int(ENGINE_DEFAULTS["tasks_per_worker"]) * 2
        finished = map_as_finished(client, _square, items(100_000))
        index, future = next(finished)
        assert len(read) <= bound + 1 and future.result() == index * index
        finished.close()  # the caller stops (an interrupt): nothing more is submitted
        assert len(read) <= bound + 1
        read.clear()
        results = {index: future.result() for index, future in map_as_finished(client, _square, items(50))}
        assert results == {i: i * i for i in range(50)} and len(read) == 50


def test_the_local_cluster_talks_tls_only():
    """The local cluster's scheduler is a tls:// address that wants the run's client certificate:
    a TLS connection without it is refused (another user of the machine cannot reach the
    workers to run code in them)."""
    import ssl

    from gustfmu.engine import dask_client

    with dask_client(workers=1) as client:
        address = client.scheduler.address
        assert address.startswith("tls://127.0.0.1:") and client.submit(abs, -3).result() == 3
        port = int(address.rsplit(":", 1)[1])
        context = ssl.create_default_context()
        context.check_hostname, context.verify_mode = False, ssl.CERT_NONE  # trusts the server: only the client is tested
        with socket.create_connection(("127.0.0.1", port), timeout=10) as raw:
            with pytest.raises((ssl.SSLError, ConnectionError)):
                with context.wrap_socket(raw) as tls:
                    tls.sendall(b"\0" * 8)
                    tls.recv(1)  # TLS 1.3: the server's "certificate required" comes here
