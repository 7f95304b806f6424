"""The live viewer: a meshcat server started and stopped around a `with` block.

The server runs in its own process group and, on Linux, dies with the thread that started it
(even on SIGKILL); `live_viewer` stops it whatever happens in the block.
"""

from __future__ import annotations

import contextlib
import ctypes
import io
import os
import selectors
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass, field

import meshcat
import zmq

from ..errors import AltsPinError


@dataclass
class LiveViewer:
    """A running meshcat server: open `url` in a browser, draw into `viewer`."""

    viewer: meshcat.Visualizer
    url: str
    zmq_url: str
    process: subprocess.Popen = field(repr=False)

    @property
    def pid(self) -> int:
        """Process id of the meshcat server."""
        return self.process.pid


def _libc_prctl() -> object | None:
    try:
        return ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return None


# Looked up here, not in the child: loading a library between fork and exec can deadlock.
_PRCTL = _libc_prctl() if sys.platform.startswith("linux") else None


def _die_with_parent() -> None:  # pragma: no cover - runs in the child before exec
    # Linux: the server gets SIGTERM when the thread that started it dies, even by SIGKILL
    # (when no finally runs). PR_SET_PDEATHSIG = 1.
    _PRCTL(1, signal.SIGTERM)


@contextlib.contextmanager
def live_viewer(timeout: float = 30.0) -> Iterator[LiveViewer]:
    """Start a meshcat server for the `with` block and stop it after, whatever happens."""
    proc = subprocess.Popen(
        [sys.executable, "-u", "-m", "meshcat.servers.zmqserver"],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        start_new_session=True,  # its own process group: Ctrl-C reaches us, we stop it
        preexec_fn=_die_with_parent if _PRCTL is not None else None,
    )
    window = None
    try:
        urls = _read_urls(proc, timeout)
        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL: we do
            window = meshcat.visualizer.ViewerWindow(urls["zmq_url"], False, [])
        # A request to a dead server would block forever: time out instead.
        window.zmq_socket.setsockopt(zmq.RCVTIMEO, int(timeout * 1000))
        window.zmq_socket.setsockopt(zmq.LINGER, 0)
        viewer = meshcat.Visualizer(window=window)
        yield LiveViewer(viewer, urls["web_url"], urls["zmq_url"], proc)
    finally:
        if window is not None:
            window.zmq_socket.close(linger=0)
        _stop(proc)


def _read_urls(proc: subprocess.Popen, timeout: float) -> dict[str, str]:
    """The two lines `zmq_url=...` and `web_url=...` the server prints when it is ready."""
    # Raw reads: a buffered readline() could hold the second line while select() waits.
    fd = proc.stdout.fileno()
    urls: dict[str, str] = {}
    buffer = b""
    deadline = time.monotonic() + timeout
    with selectors.DefaultSelector() as sel:
        sel.register(fd, selectors.EVENT_READ)
        while len(urls) < 2:
            left = deadline - time.monotonic()
            if left <= 0 or not sel.select(left):
                raise AltsPinError(f"the meshcat server did not start within {timeout:g} s")
            chunk = os.read(fd, 4096)
            if not chunk:
                proc.wait(5)
                raise AltsPinError(f"the meshcat server exited with code {proc.returncode}")
            buffer += chunk
            *lines, buffer = buffer.split(b"\n")
            for line in lines:
                key, sep, value = line.decode("utf-8", "replace").strip().partition("=")
                if sep and key in ("zmq_url", "web_url"):
                    urls[key] = value
    return urls


def _stop(proc: subprocess.Popen) -> None:
    """Stop the server's process group: SIGTERM, then SIGKILL after 5 s."""
    for sig, wait in ((signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
        if proc.poll() is not None:
            break
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, sig)
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(wait)
    if proc.stdout is not None:
        proc.stdout.close()
