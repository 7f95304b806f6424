"""`reproduce --scheduler` on dask.distributed: clusters on 127.0.0.1 that the tests start and
stop; the tables byte for byte those of `--jobs 1`, resumed after the cluster is killed, a
worker's failure said in one line."""

from __future__ import annotations

import os
import signal
import threading
import time

import pytest

pytest.importorskip("distributed")

from _dask import FailingRuns, cluster_process, local_cluster
from _sweep import CLI_ARGS, RUNS, tables
from distributed import Client

from alts_pin.cli import main
from alts_pin.paper.runs import RUNS_FILE, load_runs


def test_resume_after_the_cluster_is_killed_gives_the_tables_of_one_job(
    reference_dir, tmp_path, capsys
):
    runs = tmp_path / RUNS_FILE
    with cluster_process() as (proc, address):

        def kill_when_some_are_done() -> None:
            deadline = time.monotonic() + 300
            while time.monotonic() < deadline:
                if runs.exists() and len(runs.read_text().splitlines()) >= 3:
                    break
                time.sleep(0.05)
            os.killpg(proc.pid, signal.SIGKILL)  # scheduler and workers at once

        killer = threading.Thread(target=kill_when_some_are_done)
        killer.start()
        code = main([*CLI_ARGS, "--out", str(tmp_path), "--scheduler", address])
        killer.join()
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1 and len(err) == 1, err
    assert err[0].startswith(f"alts-pin: error: the sweep on the dask cluster at {address}")
    assert err[0].endswith("rerun the same command to resume")
    done = len(load_runs(runs))
    assert 3 <= done < RUNS

    with local_cluster() as cluster:  # a new cluster, the same command
        argv = [*CLI_ARGS, "--out", str(tmp_path), "--scheduler", cluster.scheduler_address]
        assert main(argv) == 0
    out = capsys.readouterr().out
    assert f"{RUNS} runs, {done} already in" in out
    assert f"{RUNS - done} to do on dask cluster" in out
    assert tables(tmp_path) == tables(reference_dir)  # byte for byte those of --jobs 1


def test_a_worker_failure_is_one_line(tmp_path, capsys):
    with local_cluster() as cluster, Client(cluster) as client:
        client.register_plugin(FailingRuns(seed=2))
        argv = [*CLI_ARGS, "--out", str(tmp_path), "--scheduler", cluster.scheduler_address]
        code = main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1 and len(err) == 1, err
    assert "MemoryError: worker ran out of memory on seed 2" in err[0]
    assert all(r["settings"]["seed"] != 2 for r in load_runs(tmp_path / RUNS_FILE).values())
