"""Files whole or not at all: outputs written through a temporary file and a rename, inputs read
only from regular files and only up to a size bound.

The new file gets the permissions a plain `open(path, "w")` would give (the user's umask), a
symlink is followed to its target (the link stays a link), and a target that is not a regular
file (a device such as /dev/stdout, a named pipe) is written directly, since it cannot be
replaced by a rename. No temporary file survives an error or a signal that Python sees, and an
OS error names the file the caller gave, never the temporary one.

An input (`read_bounded`) is opened without blocking (a FIFO with no writer would hang), checked
to be a regular file on the open descriptor (no race with a rename), and read up to its bound:
a device, a pipe or a file that grows past the bound is refused with a line that says which.
"""

from __future__ import annotations

import errno
import hashlib
import os
import stat
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO

from .errors import AltsPinError, OutputError

__all__ = [
    "file_kind",
    "file_sha256",
    "read_bounded",
    "sha256_of",
    "write_atomic",
    "write_bytes",
    "write_text",
]

#: Bytes a hashed file (`sha256_of`) may have: a URDF or a mesh, never a device's stream.
MAX_HASHED_BYTES = 256 * 2**20


def _umask() -> int:
    mask = os.umask(0)  # the only way to read it; set straight back
    os.umask(mask)
    return mask


def write_atomic(
    path: str | os.PathLike, write: Callable[[IO], None], binary: bool = False
) -> Path:
    """Call `write(fh)` on a file (text, or bytes with `binary`) that becomes `path` only once
    it is complete. An OS error is an OutputError (an OSError too) naming `path`."""
    try:
        return _write_atomic(Path(path), write, binary)
    except OutputError:
        raise
    except OSError as exc:  # the caller's file, never the temporary one
        raise OutputError(exc.errno, exc.strerror or str(exc), os.fspath(path)) from None


def _write_atomic(path: Path, write: Callable[[IO], None], binary: bool) -> Path:
    how, encoding = ("wb", None) if binary else ("w", "utf-8")
    try:
        mode = path.stat().st_mode  # through a symlink (/dev/stdout is one, to a pipe)
    except FileNotFoundError:
        mode = None
    if mode is not None and not stat.S_ISREG(mode):
        if stat.S_ISDIR(mode):
            raise IsADirectoryError(21, "is a directory", str(path))
        with _open_special(path, how, encoding) as fh:  # a device or a pipe: no rename
            write(fh)
        return path
    target = path.resolve() if path.is_symlink() else path
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        with os.fdopen(fd, how, encoding=encoding) as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        # mkstemp makes 0600; an existing file keeps its mode, a new one gets the umask's
        os.chmod(tmp, stat.S_IMODE(mode) if mode is not None else 0o666 & ~_umask())
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _open_special(target: Path, how: str, encoding: str | None) -> IO:
    """A device or a named pipe opened for writing; a pipe that no process reads is an error
    (opening it would wait for a reader forever)."""
    try:
        fd = os.open(target, os.O_WRONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        if exc.errno == errno.ENXIO:
            raise OSError(errno.ENXIO, "no process reads this named pipe", str(target)) from None
        raise
    os.set_blocking(fd, True)  # then written as any file: a slow reader is waited for
    return os.fdopen(fd, how, encoding=encoding)


def write_text(path: str | os.PathLike, text: str) -> Path:
    """Write `text` to `path` atomically (see `write_atomic`)."""
    return write_atomic(path, lambda fh: fh.write(text))


def write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write `data` to `path` atomically (see `write_atomic`)."""
    return write_atomic(path, lambda fh: fh.write(data), binary=True)


# ---- inputs --------------------------------------------------------------------------------
_KINDS = (
    (stat.S_ISDIR, "a folder"),
    (stat.S_ISFIFO, "a named pipe (FIFO)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def file_kind(mode: int) -> str:
    """What a file of this `st_mode` is, in words: "a regular file", "a folder", "a FIFO"..."""
    return next((what for test, what in _KINDS if test(mode)), "a regular file")


def read_bounded(
    path: str | os.PathLike,
    limit: int,
    what: str = "file",
    error: type[AltsPinError] = AltsPinError,
) -> bytes:
    """The bytes of the regular file `path`, at most `limit` of them; otherwise `error` with
    one line naming `what` and the file: not found, a folder, a device or pipe, too large."""
    name = os.fspath(path)
    try:
        fd = os.open(name, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise error(f"{what} not found: {name}") from None
    except IsADirectoryError:
        raise error(f"{what} {name!r} is a folder, not a file") from None
    except OSError as exc:
        raise error(f"cannot read {what} {name!r}: {exc.strerror or exc}") from None
    info = os.fstat(fd)
    if not stat.S_ISREG(info.st_mode):
        os.close(fd)
        raise error(f"{what} {name!r} is {file_kind(info.st_mode)}, not a regular file")
    with os.fdopen(fd, "rb") as fh:
        if info.st_size > limit:
            raise error(f"{what} {name!r} has {info.st_size:,} bytes; at most {limit:,} are read")
        try:
            data = fh.read(limit + 1)  # a file that grows while it is read is cut here
        except OSError as exc:
            raise error(f"cannot read {what} {name!r}: {exc.strerror or exc}") from None
    if len(data) > limit:
        raise error(f"{what} {name!r} has more than {limit:,} bytes; at most {limit:,} are read")
    return data


def file_sha256(path: str | os.PathLike, what: str = "file") -> str:
    """SHA-256 of a regular file of at most MAX_HASHED_BYTES; AltsPinError saying why not."""
    return hashlib.sha256(read_bounded(path, MAX_HASHED_BYTES, what)).hexdigest()


def sha256_of(path: str | os.PathLike | None, text: str | None = None) -> str | None:
    """SHA-256 of a regular file's bytes (or of `text` when there is no file); None if it is
    gone, not a regular file or larger than MAX_HASHED_BYTES."""
    if path is not None:
        try:
            return file_sha256(path)
        except AltsPinError:
            return None
    return hashlib.sha256(text.encode()).hexdigest() if text is not None else None
