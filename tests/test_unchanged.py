"""Refactoring moves no number: plans are bitwise those recorded in tests/data/plan_hashes.json.

The file holds the SHA-256 of q and qd (float64, C order) of each paper robot's one-via task
(via 1.5 s) planned with each of the four methods of RECORDED at seed 0, under the profile
`paper` (keys `robot/method`: the protocol as it stood before issue 11, whose plans that profile
reproduces) and under the default options (keys `default/robot/method`, from issue 11 on).
A change that is meant to move results re-records it (`.venv/bin/python tests/test_unchanged.py
--record`) and says here and in its commit why. Records:

- 42fc80a: before issue 8's move into the paper wing and typed results (bitwise kept by it).
- issue 9 (lean PI² loop, rollouts as a linear response, blocked integrator without
  scipy.signal, k-means and EM in numpy): the same plans to rounding — final costs within
  1.7e-11 relative of 42fc80a's, every basis kept/reverted as before — but not bitwise: the
  rollouts are sums in another order (docs/performance.md).
- issue 10 item 4 (the forcing gated once, f = h·B̄·w·(g − x0), as documented; the rollouts
  had applied h twice): every iLWR plan moves (ilwr-pi2 SCARA 3.52e6 → 3.58e6, UR5 1.01e7 →
  1.07e7, ALTS UR5 1.21e7 → 1.26e7); LWR (h ≡ 1) keeps its bits.
- issue 11 (the learner of docs/algorithm.md §12 becomes the default): the paper profile keeps
  the digests above, unchanged; the default profile's were added, recorded on the code that
  computed docs/results (72c3b09's learner).
- issue 14 (the cost as terms, a smooth default): the default profile's digests of issue 11 are
  the profile `eq31`'s now (keys `eq31/robot/method`), unchanged — eq. (31) written as a sum of
  terms prices every rollout bit for bit as before; the new default profile (rest-to-rest
  formulation, exact vias, shaped exploration) records its own under `default/`.
- issue 15 (landmarks in task space): every digest unchanged (what serves coupled costs only
  is off on a cost that separates).
- issue 16 (limits held by default, `limits="plan"`): `paper/` and `eq31/` (limits checked)
  unchanged, LWR-PI² unchanged; the default iLWR learners move to rounding amplified by
  learning, their plans within limits as before: SCARA ≤ 5e-8 rad (cost 2e-10 relative),
  UR5 ≤ 3.5e-4 rad (4e-7), planar10 ≤ 1.7e-3 rad (6e-5); with `limits="check"` they are
  bitwise issue 15's, and so are the sweeps (`paper/grid.py` plans them with limits checked).
"""

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

import alts_pin as ap

PATH = Path(__file__).parent / "data" / "plan_hashes.json"
HASHES = json.loads(PATH.read_text())
ROBOTS = ("scara", "planar10", "ur5")
RECORDED = ("lwr-pi2", "ilwr-pi2", "ilwr-pi2-restart", "alts")  # not methods added since


def _digest(result: ap.Result) -> str:
    h = hashlib.sha256()
    for a in (result.q, result.qd):
        h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    return h.hexdigest()


def _digests(robot: str, profile: str) -> dict[str, str]:
    task = ap.paper_task(robot, via=1.5)
    prefix = "" if profile == "paper" else f"{profile}/"
    return {
        f"{prefix}{robot}/{m}": _digest(ap.plan(task, m, seed=0, profile=profile)) for m in RECORDED
    }


@pytest.mark.parametrize("profile", ["paper", "eq31", "default"])
@pytest.mark.parametrize("robot", ROBOTS)
def test_plans_are_bitwise_those_recorded(robot, profile):
    prefix = f"{robot}/" if profile == "paper" else f"{profile}/{robot}/"
    recorded = {k: v for k, v in HASHES.items() if k.startswith(prefix)}
    assert len(recorded) == len(RECORDED)
    assert _digests(robot, profile) == recorded


if __name__ == "__main__":  # --record: write the current plans' digests
    import sys

    if sys.argv[1:] != ["--record"]:
        sys.exit(f"usage: {sys.argv[0]} --record   (rewrites {PATH})")
    digests = {}
    for profile in ("paper", "eq31", "default"):
        for robot in ROBOTS:
            digests.update(_digests(robot, profile))
    PATH.write_text(json.dumps(digests, indent=1) + "\n")
    print(f"wrote {len(digests)} digests to {PATH}")
