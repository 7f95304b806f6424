"""`alts-pin reproduce`: tables from runs.jsonl, and one-line errors for a bad grid."""

import shutil

from _sweep import CLI_ARGS, tables

from alts_pin.cli import main
from alts_pin.paper.runs import RUNS_FILE


def test_cli_writes_tables_and_one_line_errors(reference_dir, tmp_path, capsys):
    shutil.copy(reference_dir / RUNS_FILE, tmp_path / RUNS_FILE)
    assert main([*CLI_ARGS, "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "0 to do" in out and "reference" in out and "table.md" in out
    assert tables(tmp_path) == tables(reference_dir)
    for argv, code, what in (
        (["reproduce", "--robot", "ur5", "--task", "two-via"], 1, "two-via"),
        (["reproduce", "--robot", "scara", "--via-times", "x"], 1, "via times"),
        (["reproduce", "--robot", "scara", "--basis-counts", "4,a"], 2, "basis-counts"),
        (["reproduce", "--robot", "scara", "--set", "basis=4"], 1, "basis-counts"),
        (["reproduce", "--robot", "scara", "--methods", "alts,nope"], 1, "unknown"),
    ):
        assert main(argv) == code
        err = capsys.readouterr().err.splitlines()
        assert len(err) == 1 and err[0].startswith("alts-pin: error:") and what in err[0], err


def test_a_second_reproduce_on_the_same_folder_is_refused(tmp_path):
    import fcntl
    import os

    from _sweep import quiet, small_grid

    from alts_pin.paper.grid import SweepError
    from alts_pin.paper.reproduce import reproduce

    # another process holds the folder's lock (simulated by an open, locked file here)
    with open(tmp_path / ".lock", "w") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        fh.write("4242")
        fh.flush()
        pid = os.fork()
        if pid == 0:  # the second reproduce, in a child process (flock is per open file)
            try:
                reproduce(small_grid(), tmp_path, jobs=1, quiet=True, figures=False, log=quiet)
                os._exit(1)
            except SweepError as exc:
                os._exit(0 if "pid 4242" in str(exc) and "another --out" in str(exc) else 2)
        _, status = os.waitpid(pid, 0)
    assert os.waitstatus_to_exitcode(status) == 0
    assert not (tmp_path / RUNS_FILE).exists()  # nothing computed
