"""Speed of the learning core on this machine, printed as ratios (never asserted in tests).

    make bench      # or: .venv/bin/python benchmarks/bench_core.py

Compares the batched IIR-filter integration with a time loop vectorized over rollouts × joints
(the prototype's design: ~300 µs per 6-DOF rollout at K = 10), and times one PI²-DP update and
whole plans per method.
"""

import time

import numpy as np
from threadpoolctl import threadpool_limits

from alts_pin import load_robot, paper_task, plan
from alts_pin.core.dmp import DMP


def best_of(fn, repeat=7, number=20):
    """Best mean time per call over `repeat` batches of `number` calls, in seconds."""
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        out.append((time.perf_counter() - t0) / number)
    return min(out)


def loop_integrate(dmp, x0, g, f):
    """Semi-implicit Euler as a Python loop over time, vectorized over K × D."""
    q = np.empty_like(f)
    x, v = np.broadcast_to(x0, f.shape[:-1]).astype(float), np.zeros(f.shape[:-1])
    q[..., 0] = x
    k, c, dt = dmp.stiffness, dmp.damping, dmp.dt
    for i in range(f.shape[-1] - 1):
        v = v + dt * (-k * (x - g) - c * v + f[..., i] / dmp.tau_x**2)
        x = x + dt * v
        q[..., i + 1] = x
    return q


def main():
    dmp = DMP("ilwr", 5.0, 0.01, 5.0, 1.25)
    rng = np.random.default_rng(0)
    K, D = 10, 6
    f = rng.normal(0, 50, (K, D, 501))
    x0, g = rng.normal(size=D), rng.normal(size=D)
    with threadpool_limits(1):
        t_filter = best_of(lambda: dmp.integrate(x0, g, f))
        t_loop = best_of(lambda: loop_integrate(dmp, x0, g, f), number=5)
    print(
        f"integrate K={K} × D={D} × N=500: filter {t_filter * 1e6:.0f} µs "
        f"({t_filter / K * 1e6:.1f} µs per rollout), time loop {t_loop * 1e6:.0f} µs; "
        f"loop / filter = {t_loop / t_filter:.1f}×"
    )
    for robot in ("scara", "ur5", "planar10"):
        task = paper_task(load_robot(robot), via=(1.5,))
        times = {}
        for method in ("lwr-pi2", "ilwr-pi2", "alts"):
            res = plan(task, method, seed=0)
            times[method] = res.timing["plan_s"]
        per_update = times["ilwr-pi2"] / 500 * 1e3
        print(
            f"{robot:8s} D={len(task.joints):2d}: plan "
            + ", ".join(f"{m} {t:.2f} s" for m, t in times.items())
            + f"; ilwr-pi2 {per_update:.2f} ms per update (10 rollouts); "
            f"alts / ilwr-pi2 = {times['alts'] / times['ilwr-pi2']:.1f}×"
        )


if __name__ == "__main__":
    main()
