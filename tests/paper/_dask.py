"""Dask clusters the sweep tests start on 127.0.0.1: in this process, or in a child to kill."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
from collections.abc import Iterator

from distributed import LocalCluster, WorkerPlugin

CHILD = """
import sys, time
from distributed import LocalCluster
if __name__ == "__main__":
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1",
                           dashboard_address=None)
    print(cluster.scheduler_address, flush=True)
    while True:
        time.sleep(1)
"""


def local_cluster() -> LocalCluster:
    """Two one-thread worker processes, loopback only, no dashboard."""
    return LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None)


@contextlib.contextmanager
def cluster_process() -> Iterator[tuple[subprocess.Popen, str]]:
    """A LocalCluster in its own process group (to be killed): the process and its address."""
    proc = subprocess.Popen(
        [sys.executable, "-c", CHILD], stdout=subprocess.PIPE, text=True, start_new_session=True
    )
    try:
        address = proc.stdout.readline().strip()
        assert address.startswith("tcp://127.0.0.1:"), address
        yield proc, address
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(30)
        proc.stdout.close()


class FailingRuns(WorkerPlugin):
    """Makes every run of seed `seed` raise on the workers, as a broken worker would."""

    def __init__(self, seed: int) -> None:
        self.seed = seed

    def setup(self, worker: object) -> None:
        from alts_pin.paper import sweep

        original, seed = sweep.run_one, self.seed

        def run_one(run, keep=False):
            if run.seed == seed:
                raise MemoryError(f"worker ran out of memory on seed {seed}")
            return original(run, keep)

        sweep.run_one = run_one
