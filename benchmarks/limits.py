"""Plans within the robot's limits in one run: the exact methods on UR5 with the limits held
(`limits="plan"`: a QP per joint that exceeds one, core/limited.py) beside the same plan
checked only (`limits="check"`: today's unconstrained optimum), interleaved so that both see the
same load; the ratio constrained / unconstrained, and the goal: a constrained plan ≤ 50 ms.

Also the QP alone (`within_limits` after `optimum`, the solve the plan adds) and the search for
the smallest time scale of a task whose times admit no plan within the limits (via at 0.3 s).

    .venv/bin/python benchmarks/limits.py [--repeats 15] [--vias 0.45,0.5] [--methods ilwr-exact]

(alts-exact searches its basis for seconds, limits or not: the 50 ms goal is ilwr-exact's.)
"""

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from timer import Stat, interleaved, table

import alts_pin as ap
from alts_pin.core.config import Config
from alts_pin.core.limited import within_limits
from alts_pin.core.optimum import optimum
from alts_pin.limits import plan_bounds
from alts_pin.problems import make_dmp, problem_of

GOAL_S = 0.050  # issue 19: constrained exact plans on UR5 in 50 ms at most


def _solves(task):
    """The unconstrained solve and the solve under the limits, as callables."""
    config = Config()
    dmp = make_dmp("ilwr", task, config)
    problem = problem_of(task, config, dmp, plan_bounds(task.robot, task.joints))
    basis = dmp.initial_basis(task.n_joints, config.basis)
    return (
        lambda: optimum(dmp, basis, problem),
        lambda: within_limits(dmp, basis, problem, optimum(dmp, basis, problem)),
    )


def main() -> None:
    ap_ = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap_.add_argument("--repeats", type=int, default=15)
    ap_.add_argument("--vias", default="0.45,0.5", help="UR5 via times (s) that bind a limit")
    ap_.add_argument("--methods", default="ilwr-exact", help="e.g. ilwr-exact,alts-exact")
    args = ap_.parse_args()
    rows = []
    for via in (float(v) for v in args.vias.split(",")):
        task = ap.paper_task("ur5", via=via)
        for method in args.methods.split(","):
            free = ap.plan(task, method, limits="check")
            held = ap.plan(task, method)
            assert held.ok and not free.ok, (via, method)  # the limit binds, and holds
            plans = {"check": [], "plan": []}
            for _ in range(args.repeats):  # in turn: the same load for both
                for limits in plans:
                    res = ap.plan(task, method, limits=limits)
                    plans[limits].append(res.timing["plan_s"])
            a, b = Stat.of(plans["plan"]), Stat.of(plans["check"])
            rows.append(
                [f"ur5 via {via:g} s", method, _ms(b), _ms(a),
                 f"{a.median / b.median:.2f}x", "yes" if a.median <= GOAL_S else "NO",
                 f"{held.cost.total / free.cost.total:.2f}"]
            )  # fmt: skip
    print("ms per plan (plan_s, median [min–max]): the limits held vs checked only")
    print(
        table(
            ["task", "method", "checked only", "limits held", "ratio", "≤ 50 ms", "J ratio"],
            rows,
        )
    )
    task = ap.paper_task("ur5", via=float(args.vias.split(",")[0]))
    plain, held = _solves(task)
    got = interleaved({"optimum": plain, "optimum + QP": held}, args.repeats, 0.2)
    a, b = Stat.of(got["optimum + QP"]), Stat.of(got["optimum"])
    print(
        f"\nthe solve alone (ur5 via {task.vias[0].t:g} s): optimum {_ms(b)} ms, "
        f"+ QP {_ms(a)} ms ({a.median / b.median:.2f}x)"
    )
    slow = ap.paper_task("ur5", via=0.3)
    t0 = time.perf_counter()
    scale = ap.smallest_scale(slow, "ilwr-exact")
    took = time.perf_counter() - t0
    print(f"smallest time scale of ur5 via 0.3 s: {scale:.4g}, found in {took:.2f} s")
    median_ratio = statistics.median(float(r[4][:-1]) for r in rows)
    print(f"median ratio constrained / unconstrained: {median_ratio:.2f}x")


def _ms(stat: Stat) -> str:
    """Seconds as `median [min–max]` ms."""
    return f"{1e3 * stat.median:.1f} [{1e3 * stat.lo:.1f}–{1e3 * stat.hi:.1f}]"


if __name__ == "__main__":
    main()
