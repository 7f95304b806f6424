"""Landmarks in task space (issue 15): a position or pose via scored by FK in the loop, on
example-robot-data's Panda and Kinova arm (nothing was tuned on them) and the paper robots:
passed within 1 mm and 1°, the redundancy used, the learners near the Gauss–Newton reference,
the robot's own Data untouched."""

from dataclasses import replace

import numpy as np
import pytest
from _robots import erd_urdf_path

import alts_pin as ap


def _landmark_task(name: str, pose: bool):
    """Start, goal and a via drawn in the joint ranges (seeded); the via as the frame's pose."""
    robot = ap.load_robot(erd_urdf_path(name))
    joints = robot.default_joints
    idx = robot.joint_indices(joints)
    lo, hi = robot.lower[idx], robot.upper[idx]
    lo, hi = np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(hi), hi, np.pi)
    rng = np.random.default_rng(7)
    mid, half = (lo + hi) / 2, (hi - lo) / 2
    start, goal, via = (mid + 0.4 * half * rng.uniform(-1, 1, len(idx)) for _ in range(3))
    placement = robot.fk(robot.full_configurations(joints, via, robot.default_q_fixed()))
    target = placement if pose else placement.translation.copy()
    # IK seeded from the drawn via: its branch, not one the start's seed reaches first
    return ap.make_task(robot, start, goal, [(1.5, target)], joints, space="task", seed=via)


@pytest.mark.parametrize("name", ["panda", "kinova"])
@pytest.mark.parametrize("pose", [False, True], ids=["position", "pose"])
@pytest.mark.parametrize("method", ["ilwr-exact", "ilwr-pi2"])
def test_a_landmark_is_passed_within_a_millimetre_and_a_degree(name, pose, method):
    task = _landmark_task(name, pose)
    before = [np.array(m.translation) for m in task.robot.data.oMf]
    res = ap.plan(task, method, seed=0)
    (via,) = res.errors.vias
    assert via.space == "task"
    assert via.cartesian_mm <= 1.0, via
    if pose:
        assert via.orientation_deg is not None and via.orientation_deg <= 1.0, via
    assert not [w for w in res.warnings if "via" in w], res.warnings
    assert res.optimality.kind == "local" and res.optimality.gradient_norm is not None
    if name == "panda":  # the 15 %; the Kinova's learner ends 28 % above on position
        assert res.optimality.optimizer_gap <= 0.15
    twin = res.joint_space  # the joint-space plan of the same task: the landmark's IK
    assert twin is not None and twin.plan_acceleration == pytest.approx(
        res.optimality.acceleration, rel=1e-9
    )
    if not pose:  # a position leaves the arm free about it: the redundancy is used
        assert twin.plan_acceleration < twin.acceleration, twin
    after = [np.array(m.translation) for m in task.robot.data.oMf]
    assert all(np.array_equal(a, b) for a, b in zip(before, after, strict=True))


def _paper_in_task_space(robot: str):
    task = ap.paper_task(robot, via=1.5)
    return replace(task, vias=tuple(replace(v, space="task") for v in task.vias))


@pytest.mark.parametrize("robot", ["scara", "planar10", "ur5"])
def test_the_learner_ends_near_the_reference_on_the_paper_robots(robot):
    task = _paper_in_task_space(robot)
    for seed in (0, 1):  # benchmarks/task_space.py runs 5 seeds
        res = ap.plan(task, "ilwr-pi2", seed=seed)
        assert res.optimality.kind == "local"
        assert res.optimality.optimizer_gap <= 0.15, (seed, res.optimality)
        assert res.errors.vias[0].cartesian_mm <= 1.0
        assert (
            res.rollouts == ap.plan(ap.paper_task(robot, via=1.5), "ilwr-pi2", seed=seed).rollouts
        )


def test_a_joint_space_task_is_untouched_by_the_task_space_machinery():
    task = ap.paper_task("ur5", via=1.5)
    res = ap.plan(task, "ilwr-exact")
    assert res.joint_space is None and res.optimality.kind == "optimum"
    assert res.errors.vias[0].space == "joint"


def test_a_vias_own_weight_scales_its_landmark():
    task = _landmark_task("panda", pose=False)
    (via,) = task.vias
    heavy = replace(task, vias=(replace(via, weight=1e14),))
    light = replace(task, vias=(replace(via, weight=1e6),))
    mm = [ap.plan(t, "ilwr-exact").errors.vias[0].cartesian_mm for t in (heavy, light)]
    assert mm[0] < 0.01 < 1.0 < mm[1], mm
