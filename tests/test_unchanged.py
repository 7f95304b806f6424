"""Refactoring moved no number: plans are bitwise those of the commit before the move.

tests/data/plan_hashes.json holds the SHA-256 of q and qd (float64, C order) of each paper
robot's one-via task (via 1.5 s) planned with each method at seed 0 and default options,
recorded on commit 42fc80a (before issue 8's move into the paper wing and typed results).
A change that is meant to move results must re-record them and say why in its commit.
"""

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

import alts_pin as ap

HASHES = json.loads((Path(__file__).parent / "data" / "plan_hashes.json").read_text())


def _digest(result: ap.Result) -> str:
    h = hashlib.sha256()
    for a in (result.q, result.qd):
        h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    return h.hexdigest()


@pytest.mark.parametrize("robot", ["scara", "planar10", "ur5"])
def test_plans_are_bitwise_those_recorded_before_the_move(robot):
    task = ap.paper_task(robot, via=1.5)
    got = {f"{robot}/{m}": _digest(ap.plan(task, m, seed=0)) for m in ap.METHODS}
    assert got == {k: v for k, v in HASHES.items() if k.startswith(f"{robot}/")}
