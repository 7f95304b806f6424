"""Smoothness beside what a roboticist would use instead, in one run: a clamped cubic spline
and a minimum-acceleration B-spline QP through the same points (scipy and OSQP, in the peers'
venv: benchmarks/peer_spline.py), next to our default plans (ilwr-exact, ilwr-pi2, alts) and
eq. (31)'s exact optimum.

Per task and method: the plan's time (median of --repeats for the exact methods and the peers,
one plan for the learners), Σ q̈² over the grid, the peak |q̈|, the largest via error, and the
ratios: Σ q̈² to the cubic spline's and time to the B-spline QP's. Also our rest-to-rest bound
(the smoothness certificate's: any trajectory on the grid, exact vias, at rest at the goal).

    .venv/bin/python benchmarks/smooth.py [--repeats 10] [--robots scara,planar10,ur5]
"""

import argparse
import statistics
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import peers

import alts_pin as ap
from alts_pin.planner import METHODS

OURS = (("ilwr-exact", None), ("ilwr-pi2", None), ("alts", None), ("ilwr-exact", "eq31"))


def _tasks(robots):
    out = []
    for r in robots:
        out.append((f"{r} via 1.5 s", ap.paper_task(r, via=1.5)))
        if r != "ur5":
            out.append((f"{r} two-via", ap.paper_task(r, two_via=True)))
    return out


def _as_json(task):
    return {
        "start": task.start.tolist(), "goal": task.goal.tolist(),
        "via_t": [v.t for v in task.vias], "via_q": [v.q.tolist() for v in task.vias],
        "duration": task.duration, "dt": task.dt,
    }  # fmt: skip


def _ours(task, method, profile, repeats):
    runs = repeats if METHOD_IS_EXACT[method] else 1
    results = [ap.plan(task, method, seed=0, profile=profile) for _ in range(runs)]
    res = results[-1]
    qdd = res.qdd[:-1]
    return {
        "seconds": statistics.median(r.timing["plan_s"] for r in results),
        "acceleration": float((qdd**2).sum()),
        "peak": float(np.abs(res.qdd).max()),
        "via_error": max(v.joint_rad for v in res.errors.vias),
        "bound": res.optimality.smooth_bound,
    }


METHOD_IS_EXACT = {name: m.solver == "exact" for name, m in METHODS.items()}


def main() -> None:
    a = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    a.add_argument("--repeats", type=int, default=10)
    a.add_argument("--robots", default="scara,planar10,ur5")
    args = a.parse_args()
    tasks = _tasks(args.robots.split(","))
    status = peers.ensure()
    peer = (
        {"error": status["splines"]}
        if status["splines"]
        else peers.splines([_as_json(t) for _, t in tasks], args.repeats)
    )
    if "error" in peer:
        print(f"the spline peers did not run: {peer['error']}")
    else:
        print(f"peers: {peer['versions']}")
    print(
        "| task | method | time ms | ratio to QP | Σq̈² | ratio to spline | peak |q̈| | via error |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for k, (name, task) in enumerate(tasks):
        rows = {}
        if "error" not in peer:
            rows.update(peer["tasks"][k])
        for method, profile in OURS:
            label = method if profile is None else f"{method} ({profile})"
            rows[label] = _ours(task, method, profile, args.repeats)
        qp = rows.get("bspline-qp", {}).get("seconds")
        spline = rows.get("cubic-spline", {}).get("acceleration")
        bound = rows["ilwr-exact"]["bound"]
        for label, r in rows.items():
            t_ratio = f"{r['seconds'] / qp:.2f}" if qp else "—"
            a_ratio = f"{r['acceleration'] / spline:.3f}" if spline else "—"
            print(
                f"| {name} | {label} | {1e3 * r['seconds']:.2f} | {t_ratio} | "
                f"{r['acceleration']:.4g} | {a_ratio} | {r['peak']:.3g} | {r['via_error']:.1e} |"
            )
        print(
            f"| {name} | rest-to-rest bound (ours, on the grid) | | | {bound:.4g} | "
            f"{bound / spline:.3f} | | |"
            if spline
            else f"| {name} | bound | | | {bound:.4g} |"
        )


if __name__ == "__main__":
    main()
