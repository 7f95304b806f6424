"""Writing output files whole or not at all: a temporary file beside the target, then a rename.

The new file gets the permissions a plain `open(path, "w")` would give (the user's umask), a
symlink is followed to its target (the link stays a link), and a target that is not a regular
file (a device such as /dev/stdout, a named pipe) is written directly, since it cannot be
replaced by a rename. No temporary file survives an error or a signal that Python sees.
"""

from __future__ import annotations

import hashlib
import os
import stat
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO

__all__ = ["sha256_of", "write_atomic", "write_bytes", "write_text"]


def _umask() -> int:
    mask = os.umask(0)  # the only way to read it; set straight back
    os.umask(mask)
    return mask


def write_atomic(
    path: str | os.PathLike, write: Callable[[IO], None], binary: bool = False
) -> Path:
    """Call `write(fh)` on a file (text, or bytes with `binary`) that becomes `path` only once
    it is complete."""
    how, encoding = ("wb", None) if binary else ("w", "utf-8")
    path = Path(path)
    target = path.resolve() if path.is_symlink() else path
    try:
        mode = target.stat().st_mode
    except FileNotFoundError:
        mode = None
    if mode is not None and not stat.S_ISREG(mode):
        if stat.S_ISDIR(mode):
            raise IsADirectoryError(21, "is a directory", str(path))
        with open(target, how, encoding=encoding) as fh:  # a device or a pipe: no rename
            write(fh)
        return path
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


def write_text(path: str | os.PathLike, text: str) -> Path:
    """Write `text` to `path` atomically (see `write_atomic`)."""
    return write_atomic(path, lambda fh: fh.write(text))


def write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write `data` to `path` atomically (see `write_atomic`)."""
    return write_atomic(path, lambda fh: fh.write(data), binary=True)


def sha256_of(path: str | os.PathLike | None, text: str | None = None) -> str | None:
    """SHA-256 of a file's bytes (or of `text` when there is no file); None if it is gone."""
    if path is not None:
        try:
            return hashlib.sha256(Path(path).read_bytes()).hexdigest()
        except OSError:
            return None
    return hashlib.sha256(text.encode()).hexdigest() if text is not None else None
