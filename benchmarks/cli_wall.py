"""Wall time of `alts-pin plan --urdf ur5 --via 1.5`, split into phases, by subprocess.

start-up  = wall of `alts-pin --help` (interpreter, imports, argument parser)
task/IK   = load_robot("ur5") + the paper task (its IK), timed inside a fresh process: the
            phase is milliseconds, below the noise of a difference of two process walls
planning  = the plan's own `timing.plan_s` (read from its --json output)
output    = total − start-up − task/IK − planning (result, FK of the path, summary, JSON)
"""

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TASK = ["plan", "--urdf", "ur5", "--via", "1.5"]
HERE = Path(__file__).resolve().parent
TASK_SNIPPET = (
    "import sys, time; sys.path.insert(0, {here!r}); import ours; "
    "t = time.perf_counter(); ours.ur5_task(); print(time.perf_counter() - t)"
)


def _entry() -> list[str]:
    """The `alts-pin` console script of this interpreter's venv, else `python -m alts_pin`."""
    script = Path(sys.executable).parent / "alts-pin"
    return [str(script)] if script.exists() else [sys.executable, "-m", "alts_pin"]


def _env() -> dict:
    return dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")


def _wall(cmd: list[str], cwd: str) -> tuple[float, str]:
    """Wall seconds of a command and its stdout; a failure raises with its last stderr line."""
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, env=_env(), cwd=cwd, timeout=900)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        tail = (p.stderr.strip().splitlines() or ["?"])[-1]
        raise RuntimeError(f"{' '.join(cmd)} failed ({p.returncode}): {tail}")
    return wall, p.stdout


def commands(method_names: list[str], extra: list[str]) -> dict[str, list[str]]:
    """Every command of one round, by key."""
    alts = _entry()
    py = [sys.executable, "-c"]
    cmds = {
        "numpy+pinocchio": [*py, "import numpy, pinocchio"],
        "import alts_pin": [*py, "import alts_pin"],
        "help": [*alts, "--help"],
        "task": [*py, TASK_SNIPPET.format(here=str(HERE))],
    }
    for m in method_names:
        cmds[f"plan {m}"] = [*alts, *TASK, "--method", m, *extra, "--json", "<tmp>.json"]
    return cmds


def rounds(method_names: list[str], repeats: int, extra: list[str] = ()) -> dict:
    """Interleaved rounds of every command: {key: [wall seconds]}, and "plan_s {m}"."""
    cmds = commands(method_names, list(extra))
    out: dict[str, list[float]] = {k: [] for k in cmds}
    out.update({f"plan_s {m}": [] for m in method_names})
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(repeats):
            for key, cmd in cmds.items():
                path = Path(tmp) / "result.json"
                # cwd: a scratch folder, so `python -c` imports alts_pin as installed, not
                # whatever package folder the working directory happens to hold
                argv = [str(path) if c == "<tmp>.json" else c for c in cmd]
                wall, stdout = _wall(argv, tmp)
                out[key].append(float(stdout.split()[-1]) if key == "task" else wall)
                if key.startswith("plan "):
                    plan_s = json.loads(path.read_text()).get("timing", {}).get("plan_s")
                    out[f"plan_s {key[5:]}"].append(float(plan_s))
    return out


def shown(cmd: list[str]) -> str:
    """A command as printed: paths relative to the working directory, python as `python`."""
    parts = []
    for c in cmd:
        if c == sys.executable:
            c = "python"
        elif c.startswith("/"):
            c = os.path.relpath(c)
        elif c.startswith("import sys, time"):
            c = c.replace(str(HERE), "benchmarks")
        parts.append(f'"{c}"' if " " in c else c)
    return " ".join(parts)
