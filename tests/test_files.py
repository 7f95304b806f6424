"""Output files are written whole or not at all, with the user's umask, through symlinks."""

import os
import stat

import pytest

from alts_pin.errors import OutputError
from alts_pin.files import write_atomic, write_text


def test_a_new_file_gets_the_umask_and_no_temporary_file_is_left(tmp_path):
    old = os.umask(0o027)
    try:
        path = write_text(tmp_path / "sub" / "a.txt", "hello\n")
    finally:
        os.umask(old)
    assert path.read_text() == "hello\n"
    assert stat.S_IMODE(path.stat().st_mode) == 0o640
    assert [p.name for p in path.parent.iterdir()] == ["a.txt"]


def test_an_existing_file_keeps_its_mode_and_a_symlink_stays_a_link(tmp_path):
    real = tmp_path / "real.txt"
    real.write_text("old")
    real.chmod(0o604)
    link = tmp_path / "link.txt"
    link.symlink_to(real)
    write_text(link, "new")
    assert link.is_symlink() and real.read_text() == "new"
    assert stat.S_IMODE(real.stat().st_mode) == 0o604


def test_an_error_while_writing_leaves_the_old_file_and_no_temporary(tmp_path):
    path = tmp_path / "r.json"
    path.write_text("complete")

    def fail(fh):
        fh.write("half")
        raise RuntimeError("disk gone")

    with pytest.raises(RuntimeError):
        write_atomic(path, fail)
    assert path.read_text() == "complete" and sorted(tmp_path.iterdir()) == [path]


def test_devices_are_written_directly_and_folders_refused(tmp_path):
    write_text(os.devnull, "nothing")  # a device: no rename onto /dev/null
    assert stat.S_ISCHR(os.stat(os.devnull).st_mode)
    with pytest.raises(OutputError, match="cannot write /dev/full: No space left on device"):
        write_text("/dev/full", "x" * 100_000)  # ENOSPC reaches the caller, an OSError too
    with pytest.raises(OSError, match="is a directory"):
        write_text(tmp_path, "x")
