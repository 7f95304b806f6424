"""The command line in a process of its own, as a user runs it: what crashes (SIGSEGV) or
exhausts memory cannot be caught in-process, so these cases run with a memory cap and a timeout."""

import os
import resource
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run_cli(
    *argv, cwd=None, memory_gb=2.0, timeout=60, env=None, **kw
) -> subprocess.CompletedProcess:
    """The command in a process of its own, its address space capped (a bound on the work)."""
    cap = int(memory_gb * 2**30)

    def limits():
        resource.setrlimit(resource.RLIMIT_AS, (cap, cap))

    pipes = {"stderr": subprocess.PIPE} if "stdout" in kw else {"capture_output": True}
    return subprocess.run(
        [sys.executable, "-m", "alts_pin", *argv],
        **pipes,
        text=True,
        timeout=timeout,
        cwd=cwd,
        env={**os.environ, "PYTHONPATH": str(ROOT), **(env or {})},
        preexec_fn=limits,
        **kw,
    )


def assert_one_line(proc: subprocess.CompletedProcess, code: int, message: str) -> None:
    lines = [x for x in proc.stderr.splitlines() if not x.startswith("alts-pin: warning:")]
    assert proc.returncode == code, (proc.returncode, proc.stderr[-800:])
    assert len(lines) == 1 and lines[0].startswith("alts-pin: error: "), proc.stderr[-800:]
    assert message in lines[0], lines[0]
