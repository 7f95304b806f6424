"""benchmarks/collision.py runs and prints its three tables (--quick); no speed is asserted."""

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_collision_benchmark_runs():
    cmd = [sys.executable, str(ROOT / "benchmarks" / "collision.py"), "--quick"]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert p.returncode == 0, p.stderr
    out = p.stdout
    heads = ("1. Clearance on the UR5", "2. check_collisions", "3. One coal distance query")
    for head in (*heads, "4. The plan with two obstacles"):
        assert head in out
    assert re.search(r"rollouts/500 distances\s+\d+\s+[\d.]+ \[", out)
    assert re.search(r"-> \d+\.\d\dx the plan without obstacles", out)
    assert re.search(r"clear: 0 spans", out) and re.search(r"through: \d+ spans", out)
    assert all(k in out for k in ("mesh–mesh", "mesh–primitive", "hull–primitive"))
    assert re.search(r"ilwr-exact .* \d+\.\d\dx .* [\d.]+ mm", out)
