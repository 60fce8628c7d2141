"""Where a sweep's tasks run: a given Dask client, an existing cluster, or a LocalCluster of our own."""

from __future__ import annotations

import logging
import os
import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from distributed import Client, LocalCluster, WorkerPlugin

from spacebot.errors import SpacebotError

CONNECT_TIMEOUT_S = 10.0


def _ignore_ctrl_c() -> None:
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)


class IgnoreCtrlC(WorkerPlugin):
    """Ctrl-C in a terminal reaches the local cluster's worker processes too: they leave it to the sweep,
    which writes its finished rows and closes the cluster (no tracebacks from every worker)."""

    name = "spacebot-ignore-ctrl-c"

    def setup(self, worker: Any) -> None:
        worker.loop.add_callback(_ignore_ctrl_c)


@contextmanager
def dask_client(client: Client | None, scheduler: str | None, workers: int | None) -> Iterator[Client]:
    """``client`` as it is; or a client of the cluster at ``scheduler``, used unchanged; or a LocalCluster
    with ``workers`` processes (default: one per core) of one thread each, closed at the end."""
    if client is not None:
        yield client
        return
    if scheduler:
        try:
            remote = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError) as exc:
            raise SpacebotError(
                f"cannot reach the Dask scheduler at {scheduler} ({exc}); start one with `dask scheduler` "
                "and workers with `dask worker ADDRESS`, or leave out --scheduler for a local cluster"
            ) from None
        try:
            yield remote
        finally:
            remote.close()
        return
    n = workers or os.cpu_count() or 1
    with (
        LocalCluster(
            n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0", silence_logs=logging.ERROR
        ) as cluster,
        Client(cluster) as local,
    ):
        local.register_plugin(IgnoreCtrlC())
        yield local
