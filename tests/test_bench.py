"""The benchmark harness runs and prints every row (benchmarks/run.py --quick --no-peers).

Only that it runs and that its figures are positive and finite: no speed is asserted.
"""

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from alts_pin.planner import METHODS

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def bench(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench") / "bench.json"
    cmd = [sys.executable, str(ROOT / "benchmarks" / "run.py"), "--quick", "--no-peers"]
    p = subprocess.run([*cmd, "--json", str(out)], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    return p.stdout, json.loads(out.read_text())


def _positive(stat: dict) -> bool:
    return all(math.isfinite(stat[k]) and stat[k] > 0 for k in ("median", "min", "max"))


def _finite(stat: dict) -> bool:
    return all(math.isfinite(stat[k]) for k in ("median", "min", "max"))


def test_rollout_rows(bench):
    text, data = bench
    assert "1. µs per rollout" in text
    for kind in ("integrate", "weights", "evaluate", "loop"):
        for k in (1, 10, 100):
            assert _positive(data["rollouts_us"][f"{kind}/{k}"])
    assert text.count("ours DMP.integrate") == 3
    for label in ("movement_primitives DMP.open_loop", "euler-cython", "pydmps"):
        assert label in text
    assert all(v == {"error": "skipped (--no-peers)"} for v in data["peers_us"].values())
    assert "skipped (--no-peers)" in text


def test_update_rows(bench):
    text, data = bench
    assert "2. A whole PI² update" in text
    pi2 = [m for m, x in METHODS.items() if x.solver == "pi2"]  # the exact ones have no update
    assert set(data["update"]) == set(pi2)
    for m in pi2:
        # a difference of two short plans: finite, its sign is noise in a smoke run
        assert _finite(data["update"][m]["us_rollout"])
        assert any(line.startswith(m + " ") for line in text.splitlines())


def test_cli_rows(bench):
    text, data = bench
    assert "3. Wall time of `alts-pin plan --urdf ur5 --via 1.5`" in text
    assert {"ilwr-pi2", "alts"} <= set(data["cli_s"])
    for phases in data["cli_s"].values():
        for phase, stat in phases.items():
            assert _finite(stat)
            if not phase.startswith("output"):  # output is a difference: noise may flip it
                assert _positive(stat), phase
    for phase in ("import numpy, pinocchio", "start-up", "task/IK", "planning", "total wall"):
        assert phase in text


def test_scaling_and_reproduce_rows(bench):
    text, data = bench
    assert "4. Scaling of one update" in text
    assert set(data["scaling_exponent"]) == {"N", "K", "D"}
    assert all(math.isfinite(v) for v in data["scaling_exponent"].values())
    assert "skipped (pass --reproduce-quick)" in text
    assert data["machine"]["nproc"] >= 1 and data["machine"]["commit"]
