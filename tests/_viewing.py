"""Helpers of the viewing tests: processes they own, the HTML's commands, headless Chromium.

A test marks every process it starts with a token in its environment (children inherit it), so
that it finds and stops exactly its own meshcat servers and browsers — never another user's.
"""

from __future__ import annotations

import base64
import contextlib
import json
import os
import re
import shutil
import signal
import subprocess
import tempfile
import time
import uuid
from collections.abc import Iterator
from pathlib import Path

import umsgpack

TOKEN_VAR = "ALTS_PIN_TEST_TOKEN"


def new_token() -> str:
    return uuid.uuid4().hex


def _environ(pid: int) -> bytes:
    try:
        return Path(f"/proc/{pid}/environ").read_bytes()
    except OSError:
        return b""


def _cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
    except OSError:
        return ""


def owned_pids(token: str, needle: str = "", var: str = TOKEN_VAR) -> list[int]:
    """Live processes whose environment holds `var`=`token` (and whose command line `needle`)."""
    mark = f"{var}={token}".encode()
    out = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        pid = int(entry.name)
        if mark in _environ(pid).split(b"\0") and needle in _cmdline(pid):
            if not _is_zombie(pid):
                out.append(pid)
    return out


def _is_zombie(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] == "Z"
    except (OSError, IndexError):
        return True


def kill_pids(pids: list[int]) -> None:
    for pid in pids:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.kill(pid, signal.SIGKILL)


def wait_gone(pid: int, timeout: float = 10.0) -> bool:
    """True once `pid` has exited (or is a zombie) within `timeout` s."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if not Path(f"/proc/{pid}").exists() or _is_zombie(pid):
            return True
        time.sleep(0.05)
    return False


@contextlib.contextmanager
def tokened_env(monkeypatch) -> Iterator[str]:
    """Mark this test's children; afterwards, fail on (and stop) any meshcat server left."""
    token = new_token()
    monkeypatch.setenv(TOKEN_VAR, token)
    try:
        yield token
    finally:
        left = owned_pids(token, "meshcat.servers.zmqserver")
        kill_pids(left)
        assert not left, f"meshcat servers left running: {left}"


# ---- the page ----------------------------------------------------------------------------
def page_commands(html: str) -> list[dict]:
    """The meshcat commands embedded in a page written by alts_pin.viz, decoded."""
    blobs = re.search(r"var blobs = (\[.*?\]);", html, re.S)
    commands = re.search(r"var commands = (\[.*?\]);", html, re.S)
    assert blobs and commands, "no command list in the page"
    shared = [base64.b64decode(b) for b in json.loads(blobs.group(1))]
    pieces = json.loads(commands.group(1))
    return [
        umsgpack.unpackb(
            b"".join(shared[p] if isinstance(p, int) else base64.b64decode(p) for p in c)
        )
        for c in pieces
    ]


# ---- headless Chromium -------------------------------------------------------------------
def chromium() -> str | None:
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    return None


CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
    "--enable-unsafe-swiftshader",  # WebGL on the CPU (SwiftShader) with --disable-gpu
)


def screenshot(
    url: str, out: Path, size: tuple[int, int] = (900, 600), timeout: float = 90.0
) -> Path:
    """A PNG of `url` by headless Chromium; every process it started is stopped after."""
    exe = chromium()
    assert exe, "chromium not found"
    # Chromium's crash handler leaves the process group: find its processes by a mark.
    mark = new_token()
    env = {**os.environ, "ALTS_PIN_CHROMIUM": mark}
    with tempfile.TemporaryDirectory(prefix="alts-pin-chromium-") as profile:
        args = [
            exe,
            *CHROMIUM_FLAGS,
            f"--user-data-dir={profile}",
            f"--window-size={size[0]},{size[1]}",
            "--virtual-time-budget=8000",
            f"--screenshot={out}",
            url,
        ]
        proc = subprocess.Popen(
            args,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            start_new_session=True,
            env=env,
        )
        try:
            _, err = proc.communicate(timeout=timeout)
        finally:
            # The helpers (zygote, GPU, renderer) share its process group.
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
            kill_pids(owned_pids(mark, var="ALTS_PIN_CHROMIUM"))
    assert out.is_file(), f"chromium wrote no screenshot: {err.decode(errors='replace')[-800:]}"
    return out
