"""What a roboticist would use instead for a via-point motion, timed in the peers' venv.

Run by benchmarks/.venv-peers/bin/python (see peers.py, smooth.py), never imported by
alts_pin's process. Reads tasks as JSON on stdin — start, goal, via times and values, duration,
dt — and prints, per task and method, the median time of `--repeats` solves, Σ q̈² over the
grid (the second derivative at the grid times), the peak |q̈| and the largest via error:

- `cubic-spline`: scipy's CubicSpline through start, vias and goal, clamped (zero velocity) at
  both ends: the C² cubic spline, which minimises ∫ q̈² through the points;
- `bspline-qp`: a cubic B-spline with `--controls` control points minimising Σ q̈² over the grid
  subject to the points and zero end velocities, an equality-constrained QP solved by OSQP.

    python peer_spline.py [--repeats 20] [--controls 40] < tasks.json
"""

import argparse
import json
import sys
import time
from importlib import metadata

import numpy as np


def cubic_spline(task):
    from scipy.interpolate import CubicSpline

    knots = [0.0, *task["via_t"], task["duration"]]
    values = np.vstack([task["start"], *task["via_q"], task["goal"]])
    spline = CubicSpline(knots, values, bc_type="clamped", axis=0)
    t = np.arange(round(task["duration"] / task["dt"]) + 1) * task["dt"]
    return t, spline(t), spline(t, 2), spline(np.array(task["via_t"]))


def bspline_qp(task, controls):
    import osqp
    from scipy import sparse
    from scipy.interpolate import BSpline

    T, dt = task["duration"], task["dt"]
    t = np.arange(round(T / dt) + 1) * dt
    k = 3
    inner = np.linspace(0.0, T, controls - k + 1)
    knots = np.concatenate([[0.0] * k, inner, [T] * k])

    basis = BSpline(knots, np.eye(controls), k)  # every basis function at once

    def design(x, nu=0):
        return basis(x, nu)

    acc = design(t, 2)
    via_t = np.array(task["via_t"])
    ends = np.array([0.0, T])
    a_eq = np.vstack([design(ends), design(ends, 1), design(via_t)])
    p = sparse.csc_matrix(acc.T @ acc * dt**4)  # scaled: q̈ is O(1/dt²) of the controls
    out_q, out_a, out_v = [], [], []
    for d in range(len(task["start"])):
        rhs = np.concatenate(
            [[task["start"][d], task["goal"][d]], [0.0, 0.0], [v[d] for v in task["via_q"]]]
        )
        solver = osqp.OSQP()
        solver.setup(
            p, np.zeros(controls), sparse.csc_matrix(a_eq), rhs, rhs,
            verbose=False, eps_abs=1e-10, eps_rel=1e-10, polishing=True,
        )  # fmt: skip
        c = solver.solve().x
        out_q.append(design(t) @ c)
        out_a.append(acc @ c)
        out_v.append(design(via_t) @ c)
    return t, np.array(out_q).T, np.array(out_a).T, np.array(out_v).T


def _measure(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    _, q, qdd, via = out
    return q, qdd, via, float(np.median(times))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--controls", type=int, default=40)
    a = ap.parse_args()
    tasks = json.load(sys.stdin)
    out = {"versions": {p: metadata.version(p) for p in ("numpy", "scipy", "osqp")}, "tasks": []}
    for task in tasks:
        row = {}
        methods = {
            "cubic-spline": lambda task=task: cubic_spline(task),
            "bspline-qp": lambda task=task: bspline_qp(task, a.controls),
        }
        for name, fn in methods.items():
            _q, qdd, via, seconds = _measure(fn, a.repeats)
            err = float(np.abs(via - np.array(task["via_q"])).max()) if task["via_q"] else 0.0
            row[name] = {
                "seconds": seconds,
                "acceleration": float((qdd[:-1] ** 2).sum()),
                "peak": float(np.abs(qdd).max()),
                "via_error": err,
            }
        out["tasks"].append(row)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
