"""Sweeps: the same table for any number of jobs, and a killed sweep resumes to the same table."""

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from alts_pin import experiments as ex
from alts_pin.cli import main

ROOT = Path(__file__).resolve().parents[1]

# A small grid: 2 via times × 4 seeds × 4 methods = 32 runs of 40 updates (~2 s in one process).
VIA = "1.3,1.7"
SEEDS = 4
UPDATES = 40
CLI_ARGS = [
    "reproduce", "--robot", "scara", "--via-times", VIA, "--seeds", str(SEEDS),
    "--updates", str(UPDATES), "--quiet", "--no-figures",
]  # fmt: skip


def _grid() -> ex.Grid:
    return ex.make_grid(
        "scara", via_times=ex.parse_times(VIA), seeds=SEEDS, options={"updates": UPDATES}
    )


@pytest.fixture(scope="module")
def reference_dir(tmp_path_factory) -> Path:
    """The uninterrupted sweep, in one process."""
    out = tmp_path_factory.mktemp("sweep_jobs1")
    stats, _, _ = ex.reproduce(_grid(), out, jobs=1, quiet=True, figures=False, log=lambda *a: None)
    assert stats.computed == stats.total == 32
    return out


def _tables(out: Path) -> tuple[bytes, bytes]:
    return (out / "table.md").read_bytes(), (out / "table.csv").read_bytes()


def test_parse_times():
    times = ex.parse_times("1.25:1.95:0.05")
    assert len(times) == 15 and times[0] == 1.25 and times[-1] == 1.95 and 1.4 in times
    assert ex.parse_times("1.5, 1.25") == (1.25, 1.5)
    for bad in ("1.25:1.95", "a,b", "2:1:0.1", ""):
        with pytest.raises(ex.SweepError):
            ex.parse_times(bad)


def test_grid_checks_its_settings():
    with pytest.raises(ex.SweepError, match="two-via"):
        ex.make_grid("ur5", task="two-via")
    with pytest.raises(ex.SweepError, match="unknown"):
        ex.make_grid("scara", methods=["alts", "pi2"])
    with pytest.raises(ex.AltsPinError, match="updates"):
        ex.make_grid("scara", options={"updates": 0})
    with pytest.raises(ex.AltsPinError, match="inside"):
        ex.make_grid("scara", via_times=(6.0,))
    quick = ex.make_grid("planar10", quick=True)
    assert len(quick.runs()) == 3 * 3 * 4 and dict(quick.options)["updates"] == 400
    # the key holds every option, defaults included, and 10 and 10.0 are one setting
    plain = ex.make_grid("scara", seeds=1).runs()[0]
    assert ex.make_grid("scara", seeds=1, options={"noise": 10}).runs()[0].key == plain.key
    assert json.loads(plain.key)["options"]["noise"] == 10.0
    assert ex.make_grid("scara", seeds=1, options={"noise": 5}).runs()[0].key != plain.key
    gam = ex.make_grid("scara", task="two-via", seeds=2, basis_counts=[10, 4])
    assert gam.cases == ((1.15, 1.6),) and gam.basis_counts == (4, 10)
    assert {r.basis for r in gam.runs()} == {4, 10} and len(gam.runs()) == 2 * 2 * 4


def test_the_table_does_not_depend_on_the_number_of_jobs(reference_dir, tmp_path):
    stats, summary, _ = ex.reproduce(
        _grid(), tmp_path, jobs=2, quiet=True, figures=False, log=lambda *a: None
    )
    assert stats.computed == 32
    assert _tables(tmp_path) == _tables(reference_dir)
    # and the lines themselves hold the same numbers (only the wall time differs)
    a, b = ex.load_runs(reference_dir / ex.RUNS_FILE), ex.load_runs(tmp_path / ex.RUNS_FILE)
    assert a.keys() == b.keys()
    for k in a:
        ra, rb = dict(a[k]), dict(b[k])
        ra.pop("wall_s"), rb.pop("wall_s")
        assert ra == rb
    assert summary.mean["lwr-pi2"].n == 8


def test_a_complete_sweep_computes_nothing_more(reference_dir):
    stats = ex.sweep(_grid(), reference_dir, jobs=1, quiet=True, log=lambda *a: None)
    assert (stats.total, stats.done_before, stats.computed) == (32, 32, 0)


def test_a_truncated_runs_file_resumes_to_the_same_table(reference_dir, tmp_path):
    lines = (reference_dir / ex.RUNS_FILE).read_text().splitlines(keepends=True)
    assert len(lines) == 32
    # 11 whole lines and half of the 12th: a kill in the middle of a write
    (tmp_path / ex.RUNS_FILE).write_text("".join(lines[:11]) + lines[11][: len(lines[11]) // 2])
    stats, _, _ = ex.reproduce(
        _grid(), tmp_path, jobs=1, quiet=True, figures=False, log=lambda *a: None
    )
    assert (stats.done_before, stats.computed) == (11, 21)
    assert _tables(tmp_path) == _tables(reference_dir)
    kept = (tmp_path / ex.RUNS_FILE).read_text().splitlines()
    assert len(kept) == 32 and all(json.loads(x)["key"] for x in kept)


def test_runs_outside_the_grid_are_ignored(reference_dir, tmp_path):
    shutil.copy(reference_dir / ex.RUNS_FILE, tmp_path / ex.RUNS_FILE)
    small = ex.make_grid("scara", via_times=(1.3,), seeds=2, options={"updates": UPDATES})
    stats, summary, _ = ex.reproduce(
        small, tmp_path, jobs=1, quiet=True, figures=False, log=lambda *a: None
    )
    assert stats.computed == 0 and summary.missing == 0
    assert summary.mean["alts"].n == 2


def _cli(out: Path, *extra: str) -> subprocess.Popen:
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "OMP_NUM_THREADS": "1"}
    return subprocess.Popen(
        [sys.executable, "-m", "alts_pin", *CLI_ARGS, "--out", str(out), *extra],
        cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True,  # its own process group: the kill reaches its workers too
    )  # fmt: skip


def test_a_killed_sweep_resumes_with_the_missing_runs_only(reference_dir, tmp_path):
    runs = tmp_path / ex.RUNS_FILE
    proc = _cli(tmp_path, "--jobs", "2")
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and proc.poll() is None:
        if runs.exists() and runs.read_bytes().count(b"\n") >= 3:
            break
        time.sleep(0.005)
    assert proc.poll() is None, "the sweep ended before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)  # the group we started: the CLI and its workers
    proc.communicate(timeout=30)
    done = len(ex.load_runs(runs))
    assert 3 <= done < 32

    again = _cli(tmp_path, "--jobs", "1")
    out, err = again.communicate(timeout=120)
    assert again.returncode == 0, err
    m = re.search(r"32 runs, (\d+) already in .*, (\d+) to do", out)
    assert m and (int(m.group(1)), int(m.group(2))) == (done, 32 - done), out
    assert len(ex.load_runs(runs)) == 32
    assert _tables(tmp_path) == _tables(reference_dir)


def test_cli_writes_tables_and_one_line_errors(reference_dir, tmp_path, capsys):
    shutil.copy(reference_dir / ex.RUNS_FILE, tmp_path / ex.RUNS_FILE)
    assert main([*CLI_ARGS, "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "0 to do" in out and "reference" in out and "table.md" in out
    assert _tables(tmp_path) == _tables(reference_dir)
    for argv, code, what in (
        (["reproduce", "--robot", "ur5", "--task", "two-via"], 1, "two-via"),
        (["reproduce", "--robot", "scara", "--via-times", "x"], 1, "via times"),
        (["reproduce", "--robot", "scara", "--basis-counts", "4,a"], 2, "basis-counts"),
        (["reproduce", "--robot", "scara", "--set", "basis=4"], 2, "basis-counts"),
        (["reproduce", "--robot", "scara", "--methods", "alts,nope"], 1, "unknown"),
    ):
        assert main(argv) == code
        err = capsys.readouterr().err.splitlines()
        assert len(err) == 1 and err[0].startswith("alts-pin: error:") and what in err[0], err


def test_scheduler_without_dask_is_a_clear_error(tmp_path):
    try:
        import dask.distributed  # noqa: F401
    except ImportError:
        pass
    else:
        pytest.skip("dask.distributed is installed here")
    grid = ex.make_grid(
        "scara", via_times=(1.3,), seeds=1, methods=["ilwr-pi2"], options={"updates": 5}
    )
    with pytest.raises(ex.SweepError, match="pip install dask distributed"):
        ex.sweep(
            grid,
            tmp_path,
            jobs=1,
            quiet=True,
            scheduler="tcp://127.0.0.1:8786",
            log=lambda *a: None,
        )
    assert not ex.load_runs(tmp_path / ex.RUNS_FILE)
