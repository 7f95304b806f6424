"""Held-out calibration of the learner's defaults: none of the tasks the paper is judged by.

Tasks on generated planar arms (alts_pin.urdfgen): H1, 4 links, one via at 2.3 s, Γ = 10 (the
task that fixed `noise` and `anneal`, docs/algorithm.md §7); H2, the same arm, two vias at 1.4 s
and 3.0 s, Γ = 5; H3, 8 links, one via at 2.0 s, Γ = 10 (many joints). For every combination
of the options given it plans each method over the seeds and prints the mean optimizer gap
(cost / J* − 1), the worst via error and the mean cost. For example:

    .venv/bin/python benchmarks/calibrate.py --methods ilwr-pi2,lwr-pi2 adapt=0.02,0.05 noise=10,30
"""

import argparse
import itertools
import tempfile
from pathlib import Path

import numpy as np
from joblib import Parallel, delayed

import alts_pin as ap
from alts_pin.core.config import Config
from alts_pin.files import write_text
from alts_pin.urdfgen import planar_urdf

START, GOAL = (0.2, -0.4, 0.1, 0.5), (-0.6, 0.3, 0.9, 0.8)
TASKS = {  # name: (links, start, goal, vias, Γ)
    "H1": (4, START, GOAL, [(2.3, (0.1, -0.2, 0.6, 0.2))], 10),
    "H2": (4, START, GOAL, [(1.4, (0.1, -0.2, 0.6, 0.2)), (3.0, (-0.3, 0.2, 0.3, 0.9))], 5),
    "H3": (
        8,
        (0.0,) * 8,
        (0.4, -0.3, 0.6, 0.2, -0.5, 0.3, 0.1, -0.2),
        [(2.0, (0.2, -0.1, 0.2, 0.3, -0.2, 0.1, 0.2, -0.1))],
        10,
    ),
}


FOLDER = Path(tempfile.gettempdir()) / "alts_pin_calibration"


_MADE: dict = {}  # one task per worker process and name


def _task(name: str):
    if name not in _MADE:
        links, start, goal, vias, _ = TASKS[name]
        robot = ap.load_robot(FOLDER / f"planar{links}.urdf")
        _MADE[name] = ap.make_task(robot, start, goal, vias, cartesian=False)
    return _MADE[name]


def _one(name, method, seed, options):
    task = _task(name)
    res = ap.plan(task, method, seed=seed, basis=TASKS[name][-1], **options)
    err = max(v.joint_rad for v in res.errors.vias)
    return res.optimality.optimizer_gap, err, res.cost.total, res.timing["plan_s"]


def main() -> None:
    ap_ = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap_.add_argument("--methods", default="ilwr-pi2,alts,lwr-pi2")
    ap_.add_argument("--seeds", type=int, default=5)
    ap_.add_argument("--profile", default=None)
    ap_.add_argument("--jobs", type=int, default=2)
    ap_.add_argument("--tasks", default=",".join(TASKS))
    ap_.add_argument("options", nargs="*", help="NAME=V1,V2,... : the values to combine")
    a = ap_.parse_args()
    FOLDER.mkdir(exist_ok=True)
    for links in {t[0] for t in TASKS.values()}:  # once, before the workers read them
        write_text(FOLDER / f"planar{links}.urdf", planar_urdf(links))
    names = [o.split("=")[0] for o in a.options]
    values = [
        [Config.parse(n, v) for v in o.split("=")[1].split(",")]
        for n, o in zip(names, a.options, strict=True)
    ]
    methods, tasks = a.methods.split(","), a.tasks.split(",")
    print(
        "| setting | task | method | mean gap | worst gap | passed (5 mrad) | mean cost | plan s |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for combo in itertools.product(*values):
        opts = dict(zip(names, combo, strict=True))
        if a.profile:
            opts = ap.core.config.profile_options(a.profile) | opts
        jobs = [(t, m, s) for t in tasks for m in methods for s in range(a.seeds)]
        out = Parallel(n_jobs=a.jobs)(delayed(_one)(t, m, s, opts) for t, m, s in jobs)
        label = " ".join(f"{k}={v}" for k, v in opts.items()) or "defaults"
        for t in tasks:
            for m in methods:
                rows = [o for (tt, mm, _), o in zip(jobs, out, strict=True) if (tt, mm) == (t, m)]
                g, e, c, s = (np.array(x) for x in zip(*rows, strict=True))
                print(
                    f"| {label} | {t} | {m} | {g.mean():.3f} | {g.max():.3f} | "
                    f"{(e <= 5e-3).sum()}/{len(e)} | {c.mean():.4g} | {np.median(s):.3f} |",
                    flush=True,
                )


if __name__ == "__main__":
    main()
