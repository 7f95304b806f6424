"""Start-up of a CLI plan against the floor `python -c "import numpy, pinocchio"`, one run.

    .venv/bin/python benchmarks/startup.py [--repeats 7] [--method ilwr-exact]

Interleaved rounds of two commands, each in a fresh process: the floor, and
`alts-pin plan --urdf ur5 --via 1.5 --method M --json R`. What a plan costs beyond planning
is its wall time minus the plan's own `timing.plan_s` (imports, robot and task, certificate,
summary, JSON). Prints the medians and their ratio (the goal: at most 2x the floor).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from cli_wall import _entry

FLOOR = [sys.executable, "-c", "import numpy, pinocchio"]
# A user's shell: no thread variables (the CLI sets its own default; the floor gets none)
ENV = {k: v for k, v in os.environ.items() if not k.endswith("_NUM_THREADS")}


def _run(cmd: list[str], cwd: str) -> tuple[float, float]:
    """Wall and CPU seconds (user + system) of a command in a fresh process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, cwd=cwd, env=ENV, check=True, capture_output=True, timeout=600)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--method", default="ilwr-exact")
    args = ap.parse_args(argv)
    floor, beyond, plan_s, cpu = [], [], [], {"floor": [], "plan": []}
    with tempfile.TemporaryDirectory() as tmp:
        result = Path(tmp) / "r.json"
        plan = [*_entry(), "plan", "--urdf", "ur5", "--via", "1.5", "--method", args.method]
        plan += ["--json", str(result)]
        for _ in range(args.repeats):
            wall, c = _run(FLOOR, tmp)
            floor.append(wall)
            cpu["floor"].append(c)
            wall, c = _run(plan, tmp)
            cpu["plan"].append(c)
            seconds = json.loads(result.read_text())["timing"]["plan_s"]
            plan_s.append(seconds)
            beyond.append(wall - seconds)
    med = statistics.median
    f, b = med(floor), med(beyond)
    print(
        f"floor  python -c 'import numpy, pinocchio'   {f:.3f} s wall, "
        f"{med(cpu['floor']):.3f} CPU-s (medians of {args.repeats})"
    )
    print(
        f"plan   wall - timing.plan_s ({args.method})  {b:.3f} s "
        f"(plan_s {med(plan_s):.3f} s; the command {med(cpu['plan']):.3f} CPU-s)"
    )
    print(f"ratio  {b / f:.2f}x the floor (goal <= 2x)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
