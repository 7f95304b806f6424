"""Sweeps: the same table for any number of jobs, and a killed sweep resumes to the same table."""

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

from _sweep import CLI_ARGS, ROOT, RUNS, quiet, small_grids, tables

from alts_pin.paper.reproduce import reproduce
from alts_pin.paper.runs import RUNS_FILE, load_runs
from alts_pin.paper.sweep import sweep


def test_the_table_does_not_depend_on_the_number_of_jobs(reference_dir, tmp_path):
    stats, summary, _ = reproduce(
        small_grids(), tmp_path, jobs=2, quiet=True, figures=False, log=quiet
    )
    assert stats.computed == RUNS
    assert tables(tmp_path) == tables(reference_dir)
    # and the lines themselves hold the same numbers (only the wall time differs)
    a, b = load_runs(reference_dir / RUNS_FILE), load_runs(tmp_path / RUNS_FILE)
    assert a.keys() == b.keys()
    for k in a:
        ra, rb = dict(a[k]), dict(b[k])
        ra.pop("wall_s"), rb.pop("wall_s")
        assert ra == rb
    assert summary[0].mean["lwr-pi2"].n == summary[1].mean["lwr-pi2"].n == 8


def test_a_complete_sweep_computes_nothing_more(reference_dir):
    for grid in small_grids():
        stats = sweep(grid, reference_dir, jobs=1, quiet=True, log=quiet)
        n = len(grid.runs())
        assert (stats.total, stats.done_before, stats.computed) == (n, n, 0)


def _cli(out: Path, *extra: str) -> subprocess.Popen:
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "OMP_NUM_THREADS": "1"}
    return subprocess.Popen(
        [sys.executable, "-m", "alts_pin", *CLI_ARGS, "--out", str(out), *extra],
        cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True,  # its own process group: the kill reaches its workers too
    )  # fmt: skip


def test_a_killed_sweep_resumes_with_the_missing_runs_only(reference_dir, tmp_path):
    runs = tmp_path / RUNS_FILE
    proc = _cli(tmp_path, "--jobs", "2")
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and proc.poll() is None:
        if runs.exists() and runs.read_bytes().count(b"\n") >= 3:
            break
        time.sleep(0.005)
    assert proc.poll() is None, "the sweep ended before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)  # the group we started: the CLI and its workers
    proc.communicate(timeout=30)
    done = len(load_runs(runs))
    assert 3 <= done < RUNS

    again = _cli(tmp_path, "--jobs", "1")
    out, err = again.communicate(timeout=120)
    assert again.returncode == 0, err
    said = re.findall(r"(\d+) runs, (\d+) already in .*, (\d+) to do", out)  # one per profile
    assert [sum(int(x[k]) for x in said) for k in range(3)] == [RUNS, done, RUNS - done], out
    assert len(load_runs(runs)) == RUNS
    assert tables(tmp_path) == tables(reference_dir)
