"""The peer libraries (movement_primitives, pydmps) in their own venv, timed by subprocess.

A separate venv, not a `bench` extra of pyproject: an extra would install the peers (and
pytransform3d, and whatever numpy/scipy they resolve to) into .venv, which the tests and the
planner run on, so a peer could change the numpy our figures are measured with, and "our
process never imports them" would hold by discipline only. Here it holds by construction,
and deleting benchmarks/.venv-peers removes every trace.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
VENV = HERE / ".venv-peers"
# Pinned peers; their own dependencies float (printed with the results). movement_primitives
# declares no install requirements, but `movement_primitives.dmp` imports numpy, scipy and
# pytransform3d.
REQUIREMENTS = {
    "movement_primitives": ["movement_primitives==0.9.1", "numpy", "scipy", "pytransform3d"],
    "pydmps": ["pydmps==0.2", "numpy"],
    # what a roboticist would use instead of a DMP for a via-point motion (smooth.py)
    "splines": ["scipy", "osqp>=1,<2", "numpy"],
}
STAMP = VENV / ".installed"

# Rows of the rollout table: case key in peer_timing.py → label.
LABELS = {
    "mp-default": "movement_primitives DMP.open_loop, its default integrator",
    "mp-euler-cython-dt": "movement_primitives open_loop euler-cython, int_dt = dt = 0.01",
    "mp-euler-cython-default": "movement_primitives open_loop euler-cython, int_dt = 0.001 (dflt)",
    "mp-euler-python-dt": "movement_primitives open_loop euler (Python), int_dt = 0.01",
    "pydmps": "pydmps DMPs_discrete.rollout (dt 0.01, tau 0.2)",
}
PEER_OF = {k: "pydmps" if k == "pydmps" else "movement_primitives" for k in LABELS}


def _python() -> Path:
    return VENV / "bin" / "python"


def _run(cmd: list[str], timeout: float) -> str | None:
    """None if the command succeeded, else a one-line reason."""
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"{type(exc).__name__}: {exc}"
    if p.returncode == 0:
        return None
    lines = [ln for ln in (p.stderr + p.stdout).splitlines() if ln.strip()]
    errors = [ln for ln in lines if "error" in ln.lower()]
    return (errors or lines or [f"exit code {p.returncode}"])[-1].strip()[:200]


def ensure(log=print) -> dict[str, str | None]:
    """Create the venv and install the peers if not done yet: peer → None, or why not."""
    want = json.dumps(REQUIREMENTS, sort_keys=True)
    if STAMP.exists() and STAMP.read_text() == want and _python().exists():
        return {peer: None for peer in REQUIREMENTS}
    log(f"installing the peers into {VENV.relative_to(HERE.parent)} (once; about a minute)")
    if not _python().exists():
        why = _run([sys.executable, "-m", "venv", str(VENV)], timeout=300)
        if why:
            return {peer: f"venv: {why}" for peer in REQUIREMENTS}
    status = {}
    for peer, reqs in REQUIREMENTS.items():
        pip = [str(_python()), "-m", "pip", "install", "--quiet", "--disable-pip-version-check"]
        status[peer] = _run([*pip, *reqs], timeout=900)
    if not any(status.values()):
        STAMP.write_text(want)
    return status


def round_(target_s: float) -> dict:
    """One timing round in the peer interpreter: peer_timing.py's JSON, or {"error": reason}."""
    return _peer_json("peer_timing.py", ["--target-s", str(target_s)])


def splines(tasks: list[dict], repeats: int) -> dict:
    """peer_spline.py's JSON for `tasks` in the peer interpreter, or {"error": reason}."""
    return _peer_json("peer_spline.py", ["--repeats", str(repeats)], json.dumps(tasks))


def _peer_json(script: str, args: list[str], stdin: str | None = None) -> dict:
    """The JSON a peer script prints, run in the peer interpreter on one thread, or
    {"error": reason} (the interpreter missing, a timeout, a failure's last line)."""
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    cmd = [str(_python()), str(HERE / script), *args]
    try:
        p = subprocess.run(cmd, input=stdin, capture_output=True, text=True, timeout=600, env=env)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return {"error": f"{type(exc).__name__}: {exc}"}
    if p.returncode != 0:
        tail = (p.stderr.strip().splitlines() or [f"exit code {p.returncode}"])[-1]
        return {"error": tail[:200]}
    return json.loads(p.stdout)


def command(target_s: float) -> str:
    """The timing command as run.py prints it."""
    rel = VENV.relative_to(HERE.parent)
    return f"{rel}/bin/python benchmarks/peer_timing.py --target-s {target_s:g}  (one per round)"
