"""One timing round of the peer DMP libraries, printed as JSON on stdout.

Run by benchmarks/.venv-peers/bin/python (see peers.py), never imported by alts_pin's
process: the peers must not share our interpreter, numpy or caches. The DMP is the benchmark's
size: 6 DOF, 10 basis functions per DOF, T = 5 s at dt = 0.01 (500 steps).

    python peer_timing.py [--target-s 0.05]
"""

import argparse
import json
import sys
import time
from importlib import metadata

import numpy as np

D, N_BASIS, DURATION, DT = 6, 10, 5.0, 0.01
STEPS = round(DURATION / DT)


def _rng():
    return np.random.default_rng(0)


def movement_primitives_case(step_function: str | None, int_dt: float | None):
    """movement_primitives' `DMP.open_loop` with a given integrator (None: its defaults)."""
    from movement_primitives.dmp import DMP

    kw = {} if int_dt is None else {"int_dt": int_dt}
    dmp = DMP(n_dims=D, execution_time=DURATION, dt=DT, n_weights_per_dim=N_BASIS, **kw)
    rng = _rng()
    dmp.configure(start_y=rng.normal(size=D), goal_y=rng.normal(size=D))
    dmp.set_weights(rng.normal(0.0, 50.0, D * N_BASIS))
    if step_function is None:
        return dmp.open_loop, lambda out: len(out[0]) - 1
    return (lambda: dmp.open_loop(step_function=step_function)), lambda out: len(out[0]) - 1


def pydmps_case():
    """pydmps' `DMPs_discrete.rollout`: its canonical run time is 1, so τ = 1/5 with dt = 0.01
    gives the same 5 s in 500 steps."""
    from pydmps.dmp_discrete import DMPs_discrete

    rng = _rng()
    dmp = DMPs_discrete(
        n_dmps=D,
        n_bfs=N_BASIS,
        dt=DT,
        y0=rng.normal(size=D),
        goal=rng.normal(size=D),
        w=rng.normal(0.0, 50.0, (D, N_BASIS)),
    )
    return (lambda: dmp.rollout(timesteps=STEPS, tau=1.0 / DURATION)), lambda out: len(out[0])


CASES = {
    "mp-default": lambda: movement_primitives_case(None, None),
    "mp-euler-cython-dt": lambda: movement_primitives_case("euler-cython", DT),
    "mp-euler-cython-default": lambda: movement_primitives_case("euler-cython", None),
    "mp-euler-python-dt": lambda: movement_primitives_case("euler", DT),
    "pydmps": pydmps_case,
}


def _default_step_function() -> str:
    from movement_primitives.dmp import _dmp

    return _dmp.DEFAULT_DMP_STEP_FUNCTION


def _time(fn, target_s: float) -> float:
    """Seconds per call: one warm-up, calls per sample set to last ~target_s."""
    fn()
    t0 = time.perf_counter()
    fn()
    number = max(1, round(target_s / max(time.perf_counter() - t0, 1e-9)))
    t0 = time.perf_counter()
    for _ in range(number):
        fn()
    return (time.perf_counter() - t0) / number


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--target-s", type=float, default=0.05)
    args = ap.parse_args()
    out = {"versions": {}, "cases": {}, "python": sys.version.split()[0]}
    for dist in ("movement_primitives", "pydmps", "numpy", "scipy"):
        try:
            out["versions"][dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out["versions"][dist] = None
    for name, make in CASES.items():
        try:
            fn, steps = make()
            entry = {"s": _time(fn, args.target_s), "steps": steps(fn())}
            if name == "mp-default":
                entry["step_function"] = _default_step_function()
        except Exception as exc:  # a peer that fails is reported in its row, not fatal
            entry = {"error": f"{type(exc).__name__}: {exc}"}
        out["cases"][name] = entry
    json.dump(out, sys.stdout)
    return 0


if __name__ == "__main__":
    sys.exit(main())
