"""Fixtures of the sweep tests: one real Dask cluster for the session — a ``dask scheduler`` and
two ``dask worker`` processes on 127.0.0.1, started as subprocesses on a free port and always
stopped."""

from __future__ import annotations

import os
import subprocess
from collections.abc import Iterator
from typing import IO

import pytest
from sweep_support import BIN, Cluster, free_port, stop


@pytest.fixture(scope="session")
def dask_cluster(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Cluster]:
    """A scheduler and two single-threaded workers (each with its nanny), on 127.0.0.1."""
    from distributed import Client

    tmp = tmp_path_factory.mktemp("dask")
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = {**os.environ, "TMPDIR": str(tmp)}
    procs: list[subprocess.Popen[bytes]] = []
    logs: list[IO[bytes]] = []

    def start(name: str, *args: str) -> subprocess.Popen[bytes]:
        log = (tmp / f"{name}.log").open("wb")
        logs.append(log)
        p = subprocess.Popen(
            [str(BIN / "dask"), *args],
            stdout=log,
            stderr=subprocess.STDOUT,
            env=env,
            start_new_session=True,
        )
        procs.append(p)
        return p

    try:
        start(
            "scheduler", "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"
        )
        workers = [
            start(
                f"worker{i}",
                "worker",
                address,
                "--host",
                "127.0.0.1",
                "--nthreads",
                "1",
                "--nworkers",
                "1",
                "--no-dashboard",
                "--local-directory",
                str(tmp),
            )
            for i in range(2)
        ]
        client = Client(address, timeout="60s")
        try:
            client.wait_for_workers(2, timeout=120)
            yield Cluster(address, client, workers)
        finally:
            client.close()
    finally:
        stop(procs)
        for log in logs:
            log.close()
