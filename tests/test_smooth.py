"""The default plans are smooth (issue 14): within 10 % of the rest-to-rest minimum acceleration
through the same points, no step at the start, at rest at the end, vias met — checked against a
minimum-acceleration QP written here (dense KKT, numpy), not the code under test."""

import numpy as np
import pytest
from _robots import erd_urdf_path

import alts_pin as ap

ARMS = ("panda", "ur10", "kinova", "xarm7", "z1")  # nothing in the repository was tuned on them


def _min_acceleration(task) -> float:
    """min Σ_{i<N} q̈_i² over every trajectory on the grid from rest at the start through every
    via exactly, ending at rest at the goal: one dense KKT solve per joint."""
    n, dt = task.n_steps, task.dt
    acc = np.zeros((n, n + 1))
    acc[0, :2] = [-1.0, 1.0]  # from rest: the ghost x_{−1} is x_0
    for i in range(1, n):
        acc[i, i - 1 : i + 2] = [1.0, -2.0, 1.0]
    eq, rhs = [np.eye(1, n + 1, 0)], [task.start]
    for v, m in zip(task.vias, task.via_steps, strict=True):
        eq.append(np.eye(1, n + 1, m))
        rhs.append(v.q)
    eq += [np.eye(1, n + 1, n), np.eye(1, n + 1, n) - np.eye(1, n + 1, n - 1)]
    rhs += [task.goal, np.zeros(task.n_joints)]
    e, c = np.vstack(eq), np.vstack(rhs)
    kkt = np.block([[acc.T @ acc, e.T], [e, np.zeros((len(e), len(e)))]])
    x = np.linalg.solve(kkt, np.vstack([np.zeros((n + 1, task.n_joints)), c]))[: n + 1]
    return float(((acc @ x) ** 2).sum()) / dt**4


def _check(res, task, smooth_max=1.10):
    qdd = res.qdd
    acceleration = float((qdd[:-1] ** 2).sum())
    least = _min_acceleration(task)
    assert acceleration / least <= smooth_max, acceleration / least
    assert res.optimality.smoothness == pytest.approx(acceleration / least, rel=1e-6)
    for v, m in zip(task.vias, task.via_steps, strict=True):
        assert np.abs(res.q[m] - v.q).max() <= 1e-4
    peak = np.abs(qdd).max()
    assert np.abs(qdd[:3]).max() <= 0.1 * peak  # the first 20 ms: no step from rest
    assert np.abs(res.qd[-1]).max() <= 1e-7 and np.abs(qdd[-1]).max() <= 1e-7
    assert np.abs(res.q[-1] - task.goal).max() <= 1e-9
    return acceleration / least


@pytest.mark.parametrize(
    ("robot", "two_via"), [("scara", False), ("scara", True), ("planar10", False),
                           ("planar10", True), ("ur5", False)],
)  # fmt: skip
def test_default_exact_plans_of_the_paper_tasks_are_smooth(robot, two_via):
    task = ap.paper_task(robot, via=None if two_via else 1.5, two_via=two_via)
    res = ap.plan(task, "ilwr-exact")
    assert _check(res, task) <= 1.10
    eq31 = ap.plan(task, "ilwr-exact", profile="eq31")  # what eq. (31) costs in smoothness
    assert eq31.optimality.smoothness > 1.5  # 6–13× on one via, 1.6–2.6× on two


@pytest.mark.parametrize("method", ["ilwr-pi2", "alts"])
def test_default_learners_are_as_smooth_as_the_exact_plan(method):
    task = ap.paper_task("ur5", via=1.5)
    res = ap.plan(task, method, seed=0)
    _check(res, task)
    assert res.optimality.optimizer_gap <= 0.05


def _arm_task(name: str, rng: np.random.Generator):
    robot = ap.load_robot(erd_urdf_path(name))
    joints = robot.default_joints
    idx = robot.joint_indices(joints)
    lo, hi = robot.lower[idx], robot.upper[idx]
    lo, hi = np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(hi), hi, np.pi)
    mid, half = (lo + hi) / 2, (hi - lo) / 2
    start, goal, via = (mid + 0.5 * half * rng.uniform(-1, 1, len(idx)) for _ in range(3))
    return ap.make_task(robot, start, goal, [(1.5, via)], joints=joints, cartesian=False)


@pytest.mark.parametrize("name", ARMS)
def test_default_plans_of_example_robot_data_arms_are_smooth(name):
    task = _arm_task(name, np.random.default_rng(7))
    # the formulation's smoothness, unconstrained: random points may need more than the limits
    # allow (UR10, Kinova), and a plan held to them is smooth only as far as they let it be
    _check(ap.plan(task, "ilwr-exact", limits="check"), task)


def test_a_panda_joint_that_ends_where_it_starts_passes_its_via_with_no_option():
    robot = ap.load_robot(erd_urdf_path("panda"))
    joints = robot.default_joints
    home = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
    via = home + np.array([0.3, 0.2, -0.3, 0.3, 0.2, -0.2, 0.3])
    task = ap.make_task(robot, home, home, [(1.5, via)], joints=joints, cartesian=False)
    res = ap.plan(task, "ilwr-exact")
    assert res.warnings == [] or all("velocity" not in w for w in res.warnings)
    assert np.abs(res.q[150] - via).max() <= 1e-4
    _check(res, task)
    # the paper's (g − x0) scaling gives those joints no forcing at all
    paper = ap.plan(task, "ilwr-exact", profile="eq31")
    assert np.abs(paper.q[150] - via).max() > 0.1


def test_a_via_the_basis_cannot_reach_is_said_before_planning_with_the_latest_time():
    robot = ap.load_robot("scara")
    joints = ("q1", "q2", "q3")
    late = ap.make_task(robot, [0, 0, 0], [0.7, 1.2, 0.1], [(4.9, [0.3, 0.6, 0.2])], joints=joints)
    res = ap.plan(late, "ilwr-exact", limits="check")  # the reach warning, not the limits
    (said,) = [w for w in res.warnings if w.startswith("via at 4.9 s: the basis cannot")]
    latest = float(said.split("via time that works is ")[1].split(" s")[0])
    assert 4.5 < latest < 4.9
    moved = ap.make_task(
        robot, [0, 0, 0], [0.7, 1.2, 0.1], [(latest, [0.3, 0.6, 0.2])], joints=joints
    )
    assert not any(
        "cannot reach" in w for w in ap.plan(moved, "ilwr-exact", limits="check").warnings
    )
    with pytest.raises(ap.TaskError, match="holds still"):
        ap.plan(ap.make_task(robot, [0, 0, 0], [0.7, 1.2, 0.1], [(4.99, [0.3, 0.6, 0.2])],
                             joints=joints), "ilwr-exact")  # fmt: skip
