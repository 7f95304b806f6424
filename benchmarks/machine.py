"""What the benchmark figures were measured on and with: the code's commit, the CPU, the
load, the versions and the thread pools."""

import datetime
import os
import platform
import subprocess
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_info, threadpool_limits


def _git(cwd: Path, *args: str) -> str:
    try:
        p = subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True, timeout=30)
    except OSError:
        return "?"
    return p.stdout.strip() if p.returncode == 0 else "?"


def machine() -> dict:
    """What the figures were measured on and with."""
    import alts_pin

    model = "?"
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            model = line.split(":", 1)[1].strip()
            break
    caches = []
    for idx in sorted(Path("/sys/devices/system/cpu/cpu0/cache").glob("index*")):
        try:
            kind = (idx / "type").read_text().strip()
            level, size = (idx / "level").read_text().strip(), (idx / "size").read_text().strip()
        except OSError:
            continue
        if kind != "Instruction":
            caches.append(f"L{level} {size}")
    with threadpool_limits(1):
        blas = [
            f"{i['prefix']} {i['version'] or ''} ({i.get('architecture') or i['user_api']}): "
            f"{i['num_threads']}"
            for i in threadpool_info()
        ]
    # the commit of the code measured: the checkout holding the imported package
    pkg = Path(alts_pin.__file__).resolve().parent
    commit = _git(pkg.parent, "rev-parse", "--short", "HEAD")
    changed = _git(pkg.parent, "status", "--porcelain", "--", pkg.name)
    dirty = [ln for ln in changed.splitlines() if ln.strip()]
    return {
        "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "commit": commit,
        "dirty_files": len(dirty),
        "alts_pin": str(pkg),
        "nproc": len(os.sched_getaffinity(0)),
        "cpu": model,
        "caches": ", ".join(caches) or "?",
        "load_start": " ".join(f"{x:.2f}" for x in os.getloadavg()),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "blas": blas,
        "openblas_coretype": os.environ.get("OPENBLAS_CORETYPE"),
    }


def print_machine(m: dict) -> None:
    if m["commit"] == "?":
        where = "not in a git checkout"
    else:
        dirty = f", {m['dirty_files']} uncommitted file(s) in it" if m["dirty_files"] else ""
        where = f"commit {m['commit']}{dirty}"
    print(f"alts-pin benchmarks, {m['date']}")
    print(f"alts_pin imported from {m['alts_pin']} ({where})")
    print(f"machine: {m['nproc']} CPU(s), {m['cpu']}, caches (cpu0) {m['caches']}")
    print(f"load average {m['load_start']} (start)")
    print(f"python {m['python']}, numpy {m['numpy']}")
    print(f"threads per library (threadpoolctl): {'; '.join(m['blas']) or 'none'}")
    print("  in process: threadpool_limits(1); subprocesses: OMP/OPENBLAS/MKL_NUM_THREADS=1")
    if m["openblas_coretype"]:
        print(f"OPENBLAS_CORETYPE={m['openblas_coretype']} (set by the machine, kept)")
