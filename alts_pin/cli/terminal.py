"""What the command line writes on its streams: text without control characters (names come
from files: a URDF's joint names, a result's robot), data as UTF-8 bytes, and a stdout that may
fail without losing the command's files.

`Stream` wraps stdout and stderr for one command. Text written to it loses the characters a
terminal would obey (escape sequences, backspaces, bidirectional overrides; stdout also loses
carriage returns, stderr keeps them for the progress bar). A reader that goes away (`| head`)
silences the stream; any other failure (`> /dev/full`) is kept and reported by `failure` once the
command has written its files. `write_data` sends bytes as they are (`--csv -`).
"""

from __future__ import annotations

import contextlib
import os
import re

__all__ = ["Stream", "printable"]

# C0 and C1 controls but tab and newline, DEL, and the bidirectional embeddings, overrides and
# isolates (text that reads in another order than it is written)
_BIDI = "\u200e\u200f\u202a-\u202e\u2066-\u2069"
_CONTROL = re.compile(f"[\x00-\x08\x0b-\x1f\x7f-\x9f{_BIDI}]")
_CONTROL_BUT_CR = re.compile(f"[\x00-\x08\x0b\x0c\x0e-\x1f\x7f-\x9f{_BIDI}]")


def printable(text: str, keep_cr: bool = False) -> str:
    """`text` without the characters a terminal would obey (tab and newline kept)."""
    return (_CONTROL_BUT_CR if keep_cr else _CONTROL).sub("", text)


class Stream:
    """A text stream for one command: printable text, data bytes, failures kept for the end."""

    def __init__(self, stream, keep_cr: bool = False) -> None:
        self._stream, self._keep_cr = stream, keep_cr
        self._broken = False
        self.error: OSError | None = None  # the first failure other than a closed reader
        with contextlib.suppress(AttributeError, ValueError, OSError):
            # an ASCII-only locale must not turn a joint name into a UnicodeEncodeError
            stream.reconfigure(errors="backslashreplace")

    @property
    def raw(self) -> object:
        """The stream itself (for our own text that needs carriage returns: progress bars)."""
        return self._stream

    def write(self, text: str) -> int:
        if not self._broken:
            self._guarded(self._stream.write, printable(text, self._keep_cr))
        return len(text)

    def write_data(self, data: bytes) -> None:
        """Bytes as they are (an export on stdout), after the text written so far."""
        if self._broken:
            return
        self.flush()
        target = getattr(self._stream, "buffer", None)
        if target is None:
            self._guarded(self._stream.write, data.decode("utf-8"))
        else:
            self._guarded(target.write, data)
            self._guarded(target.flush)

    def flush(self) -> None:
        if not self._broken:
            self._guarded(self._stream.flush)

    def _guarded(self, call, *args) -> None:
        try:
            call(*args)
        except BrokenPipeError:
            self._close()
        except OSError as exc:
            self.error = self.error or exc
            self._close()

    def _close(self) -> None:
        self._broken = True
        with contextlib.suppress(OSError, ValueError):  # and no complaint when Python exits
            os.dup2(os.open(os.devnull, os.O_WRONLY), self._stream.fileno())

    def __getattr__(self, name: str) -> object:
        return getattr(self._stream, name)
