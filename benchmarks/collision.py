"""Speed of the clearance functions and of the exact collision check, UR5 with two obstacles.

    .venv/bin/python benchmarks/collision.py            # ~1 min
    .venv/bin/python benchmarks/collision.py --quick    # smoke run, seconds

1. `Clearance.distances` / `.evaluate` (distances and Jacobians): µs per configuration, in
   batches as a learner would pass them, and what 2,505 rollouts × 20 or 50 checked steps
   would add to a plan, as a ratio to the time of the same `ilwr-pi2` plan without obstacles.
2. `check_collisions` over the plan's 501 steps: cold (first check of a robot: capsules and
   hulls fitted; the meshes already read) and warm; a plan clear of the obstacles and one that
   runs through them; beside the same answer from `computeDistances` at every step.
3. What one coal query costs per kind of pair (mesh–mesh, mesh–primitive, hull–primitive).
4. The integrated plan: the same UR5 task planned with two obstacles on its path (a 10 cm box
   at 0.9 s, a 5 cm ball at 3 s: the clearance term in the cost) and without, by `ilwr-exact`
   and `ilwr-pi2`, in alternation: the ratio of their times, the final exact check's seconds
   (`Result.timing["collision_s"]`) and the clearance each plan keeps.

Medians of interleaved rounds with their min–max (benchmarks/timer.py); nothing is asserted.
"""

import argparse
import sys
import time
from dataclasses import replace

import numpy as np
import ours
import pinocchio as pin
from timer import Stat, interleaved, num, table

import alts_pin as ap
from alts_pin.clearance import Clearance
from alts_pin.collision import check_collisions
from alts_pin.collision_scene import mesh_hulls, pair_indices, scene_geometry
from alts_pin.obstacles import Box, Sphere

ROLLOUTS = 2505  # a plan's rollouts (the learners' budget)


def scene(res, clear: bool):
    """A sphere (5 cm radius) on the plan's tool path at 1 s and a 10 cm box on it at 0.5 s
    (between start and via); 25 cm above the path when `clear` (the arm passes 2-6 cm below)."""
    ee = np.asarray(res.ee_path)
    lift = np.array([0.0, 0.0, 0.25 if clear else 0.0])
    return (Sphere(tuple(ee[100] + lift), 0.05), Box(tuple(ee[50] + lift), (0.1, 0.1, 0.1)))


def clearance_rows(task, res, obstacles, settings) -> tuple[list[list[str]], dict]:
    """µs per configuration of distances and of distances + Jacobians: rollout-like batches
    (the plan's steps, every 10th, with 0.05 rad of noise: near the path, as rollouts are) and
    scattered ones (0.5 rad around the start: more pairs come near)."""
    cl = Clearance(task.robot, task.joints, task.q_fixed, obstacles)
    rng = np.random.default_rng(0)
    steps = res.q[::10]
    cases, sizes = {}, {}
    for B in settings["batches"]:
        rollouts = -(-B // len(steps))
        near = res.q[None, ::10] + 0.05 * rng.normal(size=(rollouts, *steps.shape))
        batches = {
            "rollouts": near.reshape(-1, len(task.joints))[:B],
            "scattered": task.start + 0.5 * rng.normal(size=(B, len(task.joints))),
        }
        for what, Q in batches.items():
            cases[f"{what}/{B} distances"] = lambda Q=Q: cl.distances(Q)
            cases[f"{what}/{B} + Jacobians"] = lambda Q=Q: cl.evaluate(Q)
            sizes[f"{what}/{B} distances"] = sizes[f"{what}/{B} + Jacobians"] = B
    samples = interleaved(cases, settings["repeats"], settings["target_s"])
    stats = {k: Stat.of(v).scaled(1e6 / sizes[k]) for k, v in samples.items()}
    rows = [[k, str(len(cl.pairs)), stats[k].text()] for k in cases]
    return rows, stats


def plan_seconds(task, repeats: int) -> Stat:
    ap.plan(task, "ilwr-pi2", seed=0, updates=2)  # warm-up
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        ap.plan(task, "ilwr-pi2", seed=0)
        out.append(time.perf_counter() - t0)
    return Stat.of(out)


def check_rows(task, res, settings) -> list[list[str]]:
    robot = task.robot
    rows = []
    for clear in (True, False):
        obstacles = scene(res, clear)
        what = "clear" if clear else "through"
        cold = ap.load_robot("ur5")  # a new robot: its capsules and hulls are fitted again
        cold.collision_model  # noqa: B018  (the meshes read once, outside the timing)
        t0 = time.perf_counter()
        report = check_collisions(cold, task.joints, res.t, res.q, task.q_fixed, obstacles)
        first = time.perf_counter() - t0
        warm, cpu = [], []
        for _ in range(settings["repeats"]):
            t0, c0 = time.perf_counter(), time.process_time()
            check_collisions(robot, task.joints, res.t, res.q, task.q_fixed, obstacles)
            warm.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
        brute = _brute_force_seconds(robot, task, res, obstacles, report, settings["brute_steps"])
        near = min((c.deepest.distance for c in report.collisions), default=report.min_clearance)
        rows.append(
            [
                f"{what}: {len(report.collisions)} spans, closest {1000 * near:.1f} mm",
                str(len(report.pairs)),
                str(report.exact_queries),
                num(first),
                Stat.of(warm).text(),
                Stat.of(cpu).text(),
                num(brute * len(res.t)),
            ]
        )
    return rows


def _brute_force_seconds(robot, task, res, obstacles, report, steps: int) -> float:
    """Seconds per step of computeDistances over the report's pairs (on `steps` steps)."""
    meshes = robot.collision_model
    gm = scene_geometry(meshes, obstacles, pair_indices(meshes, report.pairs))
    gd, data = pin.GeometryData(gm), robot.model.createData()
    qm = robot.model_q(robot.full_configurations(task.joints, res.q, task.q_fixed))
    pick = np.linspace(0, len(qm) - 1, steps).astype(int)
    t0 = time.perf_counter()
    for s in pick:
        pin.computeDistances(robot.model, data, gm, gd, qm[s])
    return (time.perf_counter() - t0) / steps


def query_rows(task, res, obstacles) -> list[list[str]]:
    """µs per coal distance query, by kind of pair, over the plan's steps."""
    robot = task.robot
    hulls = mesh_hulls(robot)
    base = robot.collision_model
    kinds = {"mesh–mesh": [], "mesh–primitive": [], "hull–hull": [], "hull–primitive": []}
    n = base.ngeoms
    # the moving meshes against the obstacles; the base's mesh against the arm beyond it
    pairs = [(i, n + k) for i in range(1, n - 1) for k in range(len(obstacles))]
    pairs += [(0, i) for i in range(3, n - 1)]
    models = {
        "mesh": scene_geometry(base, obstacles, pairs),
        "hull": scene_geometry(base, obstacles, pairs, hulls),
    }
    qm = robot.model_q(robot.full_configurations(task.joints, res.q, task.q_fixed))
    data = robot.model.createData()
    for name, gm in models.items():
        gd = pin.GeometryData(gm)
        for s in range(0, len(qm), 25):
            pin.updateGeometryPlacements(robot.model, data, gm, gd, qm[s])
            for k, cp in enumerate(gm.collisionPairs):
                t0 = time.perf_counter()
                pin.computeDistance(gm, gd, k)
                dt = time.perf_counter() - t0
                other = "primitive" if cp.second >= base.ngeoms else name
                kinds[f"{name}–{other}"].append(dt)
    return [[k, str(len(v)), num(1e6 * float(np.median(v)))] for k, v in kinds.items() if v]


def plan_scene(res) -> tuple:
    """Two obstacles on the plan's tool path: a 10 cm box at 0.9 s (7 cm from the arm at the
    via) and a 5 cm ball at 3 s."""
    ee = np.asarray(res.ee_path)
    return (Box(tuple(ee[90]), (0.1, 0.1, 0.1)), Sphere(tuple(ee[300]), 0.05))


def integrated_rows(task, res, rounds: int, methods=("ilwr-exact", "ilwr-pi2")) -> list:
    """Plan seconds with and without the two obstacles, alternating, and their ratio."""
    blocked = replace(task, obstacles=plan_scene(res))
    rows = []
    for method in methods:
        ap.plan(blocked, method, seed=0, updates=2)  # warm-up: capsules, meshes, hulls
        free, held, checks = [], [], []
        for _ in range(rounds):
            for which, out in ((task, free), (blocked, held)):
                t0 = time.perf_counter()
                r = ap.plan(which, method, seed=0)
                out.append(time.perf_counter() - t0)
                if which is blocked:
                    checks.append(r.timing["collision_s"])
                    kept = check_collisions(
                        task.robot,
                        task.joints,
                        r.t,
                        r.q,
                        task.q_fixed,
                        blocked.obstacles,
                        self_collision=False,
                    ).min_clearance
        a, b = Stat.of(free), Stat.of(held)
        rows.append(
            [method, a.text(), b.text(), f"{b.median / a.median:.2f}x", Stat.of(checks).text(),
             f"{1000 * kept:.1f} mm"]
        )  # fmt: skip
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer, shorter samples")
    args = parser.parse_args(argv)
    settings = (
        {"repeats": 2, "target_s": 0.01, "batches": (500,), "brute_steps": 5, "plans": 1}
        if args.quick
        else {
            "repeats": 5,
            "target_s": 0.2,
            "batches": (100, 500, 2505),
            "brute_steps": 50,
            "plans": 3,
        }
    )
    task = ours.ur5_task()
    res = ap.plan(task, "ilwr-exact", seed=0)
    obstacles = scene(res, clear=True)
    print("1. Clearance on the UR5, two obstacles near the path (µs per configuration)")
    rows, stats = clearance_rows(task, res, obstacles, settings)
    print(table(["batch", "pairs", "µs per configuration"], rows))
    plan_s = plan_seconds(task, settings["plans"])
    per = stats[f"rollouts/{settings['batches'][-1]} distances"].median * 1e-6
    print(f"\nilwr-pi2 plan without obstacles: {plan_s.text()} s")
    for steps in (20, 50):
        extra = ROLLOUTS * steps * per
        ratio = (plan_s.median + extra) / plan_s.median
        print(
            f"  + distances of {ROLLOUTS} rollouts × {steps} steps: {num(extra)} s "
            f"-> {ratio:.2f}x the plan without obstacles"
        )
    print("\n2. check_collisions, UR5, 501 steps, two obstacles, self-collision on (s)")
    heads = ["plan vs obstacles", "pairs", "coal queries", "cold", "warm", "warm, CPU"]
    heads.append("computeDistances")
    print(table(heads, check_rows(task, res, settings)))
    print("\n3. One coal distance query (µs, median over the plan's steps)")
    print(table(["pair", "queries", "µs"], query_rows(task, res, scene(res, clear=False))))
    print("\n4. The plan with two obstacles on its path against the same plan without (s)")
    heads = ["method", "without", "with two obstacles", "ratio", "final check", "clearance kept"]
    methods = ("ilwr-exact",) if args.quick else ("ilwr-exact", "ilwr-pi2")
    print(table(heads, integrated_rows(task, res, settings["plans"], methods)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
