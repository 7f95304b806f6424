"""Task-space landmarks in one run: per robot and method, the plan in task space (`space="task"`:
the via scored by FK in the loop) beside the joint-space plan of the same task (the landmark's
IK), over seeds: the learners' gap to the Gauss–Newton reference, the via error (mm, and
degrees for a pose), the acceleration against the joint-space plan's, and the time ratio.

    .venv/bin/python benchmarks/task_space.py [--seeds 5] [--robots scara,planar10,ur5,panda]
        [--methods ilwr-exact,ilwr-pi2] [--pose] [--jobs 2]

The paper robots plan their one-via task (via at 1.5 s) with its landmark in task space; the
Panda (example-robot-data, 7 joints) a reach whose landmark is not on the straight joint path.
"""

import argparse
import statistics
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
from joblib import Parallel, delayed

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from _robots import erd_urdf_path

import alts_pin as ap

PANDA_START = [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8]
PANDA_GOAL = [0.8, 0.2, 0.3, -1.6, 0.2, 1.8, 1.2]


def task_of(name: str, pose: bool):
    """The task of a robot with its via in task space (a pose if `pose`)."""
    if name in ("scara", "planar10", "ur5"):
        task = ap.paper_task(name, via=1.5)
        robot = task.robot
    else:
        robot = ap.load_robot(erd_urdf_path(name))
        joints = robot.default_joints
        mid = robot.full_configurations(
            joints, (np.array(PANDA_START) + PANDA_GOAL) / 2 + 0.25, robot.default_q_fixed()
        )
        task = ap.make_task(robot, PANDA_START, PANDA_GOAL, [(1.5, robot.fk(mid))], joints)
    vias = []
    for v in task.vias:
        placement = robot.fk(task.full_q(v.q))
        rotation = placement.rotation.copy() if pose else None
        vias.append(replace(v, position=placement.translation.copy(), rotation=rotation))
    return replace(task, vias=tuple(vias)), task


def one(name: str, method: str, seed: int, pose: bool, repeats: int) -> dict:
    task, joint_task = task_of(name, pose)
    joint_task = replace(joint_task, vias=tuple(replace(v, rotation=None) for v in joint_task.vias))
    task = replace(task, vias=tuple(replace(v, space="task") for v in task.vias))
    times = {"joint": [], "task": []}
    for _ in range(repeats):  # in turn, so that both see the same load
        joint = ap.plan(joint_task, method, seed=seed)
        res = ap.plan(task, method, seed=seed)
        times["joint"].append(joint.timing["plan_s"])
        times["task"].append(res.timing["plan_s"])
    via = res.errors.vias[0]
    return {
        "gap": res.optimality.optimizer_gap,
        "mm": via.cartesian_mm,
        "deg": via.orientation_deg or 0.0,
        "acc": res.optimality.acceleration,
        "joint_acc": joint.optimality.acceleration,
        "s": statistics.median(times["task"]),
        "joint_s": statistics.median(times["joint"]),
        "ok": bool(res.ok),
    }


def main() -> None:
    ap_ = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap_.add_argument("--seeds", type=int, default=5)
    ap_.add_argument("--robots", default="scara,planar10,ur5,panda")
    ap_.add_argument("--methods", default="ilwr-exact,ilwr-pi2")
    ap_.add_argument("--pose", action="store_true", help="a pose via (position and rotation)")
    ap_.add_argument("--jobs", type=int, default=1)
    ap_.add_argument("--repeats", type=int, default=5, help="plans per exact method (median)")
    args = ap_.parse_args()
    cells = [
        (r, m, s)
        for r in args.robots.split(",")
        for m in args.methods.split(",")
        for s in range(1 if m.endswith("exact") else args.seeds)
    ]
    rows = Parallel(n_jobs=args.jobs)(
        delayed(one)(r, m, s, args.pose, args.repeats if m.endswith("exact") else 1)
        for r, m, s in cells
    )
    print(
        f"{'robot':<9} {'method':<11} {'runs':>4} {'gap max':>8} {'mm max':>7} {'deg max':>7} "
        f"{'acc/joint':>9} {'time/joint':>10} {'all ok':>6}"
    )
    for r in args.robots.split(","):
        for m in args.methods.split(","):
            got = [row for (rr, mm, _), row in zip(cells, rows, strict=True) if (rr, mm) == (r, m)]
            ratio = statistics.median(g["s"] for g in got) / statistics.median(
                g["joint_s"] for g in got
            )
            print(
                f"{r:<9} {m:<11} {len(got):>4} {max(g['gap'] for g in got):>8.4f} "
                f"{max(g['mm'] for g in got):>7.3f} {max(g['deg'] for g in got):>7.3f} "
                f"{statistics.median(g['acc'] / g['joint_acc'] for g in got):>9.3f} "
                f"{ratio:>9.2f}x {all(g['ok'] for g in got)!s:>6}"
            )


if __name__ == "__main__":
    main()
