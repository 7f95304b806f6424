"""Tasks as data: make_task and Task validation (the paper's presets: tests/paper/)."""

import dataclasses
import math

import numpy as np
import pytest

from alts_pin import IKError, Task, TaskError, Via, load_robot, make_task, paper_task


@pytest.fixture(scope="module")
def robots():
    return {name: load_robot(name) for name in ("ur5", "scara", "planar10")}


def test_task_is_frozen(robots):
    t = paper_task(robots["scara"])
    with pytest.raises(dataclasses.FrozenInstanceError):
        t.duration = 3.0
    with pytest.raises(ValueError, match="read-only"):
        t.start[0] = 1.0
    with pytest.raises(ValueError, match="read-only"):
        t.vias[0].q[0] = 1.0


def test_full_q_and_indices(robots):
    t = paper_task(robots["scara"])
    assert t.joint_index.tolist() == [0, 1, 2]
    Q = t.full_q(np.ones((7, 5, 3)))
    assert Q.shape == (7, 5, 4) and np.all(Q[..., :3] == 1) and np.all(Q[..., 3] == 0)
    with pytest.raises(TaskError, match="3 planned joint values"):
        t.full_q(np.ones(4))


# ---- make_task ---------------------------------------------------------------------------
def test_make_task_cartesian_points(robots):
    r = robots["ur5"]
    start, via, goal = (0.3, 0.3, 0.4), (0.35, 0.2, 0.3), (0.2, 0.4, 0.2)
    t = make_task(r, start, goal, [(2.0, via)], seed=(1.5, -1.5, 1.5, -1.5, -1.5, 0))
    assert np.linalg.norm(r.position(t.start) - start) < 1e-6
    assert np.linalg.norm(r.position(t.vias[0].q) - via) < 1e-6
    assert np.linalg.norm(r.position(t.goal) - goal) < 1e-6
    # A full pose is accepted too.
    M = r.fk(t.goal)
    t2 = make_task(r, t.start, M)
    assert np.linalg.norm(r.position(t2.goal) - M.translation) < 1e-6


def test_make_task_three_joints_needs_cartesian_flag(robots):
    r = robots["scara"]
    joints = ("q1", "q2", "q3")
    jt = make_task(r, (0, 0, 0), (0.1, 0.2, 0.0), [(1.0, (0.0, 0.5, 0.0))], joints)
    assert jt.vias[0].q.tolist() == [0.0, 0.5, 0.0]  # 3 values = joint values when D == 3
    # cartesian=True: every 3-value point is a position (m); q4 is held, so z = l0 = 0.1.
    ct = make_task(
        r, (0, 0.2, 0.1), (-0.16, 0.045, 0.1), [(1.0, (-0.05, 0.15, 0.1))], joints, cartesian=True
    )
    assert ct.start == pytest.approx([0, 0, 0], abs=1e-6)
    assert ct.goal == pytest.approx([0.7068, 1.17964, 0], abs=1e-4)  # the paper's goal, by IK
    assert np.array_equal(ct.vias[0].position, [-0.05, 0.15, 0.1])
    assert np.linalg.norm(r.position(ct.full_q(ct.vias[0].q)) - [-0.05, 0.15, 0.1]) < 1e-6


def test_make_task_value_errors(robots):
    r = robots["scara"]
    with pytest.raises(TaskError, match=r"start: expected 4 joint values .* got 2"):
        make_task(r, (0, 0), (0, 0, 0, 0))
    with pytest.raises(TaskError, match="goal: values must be finite"):
        make_task(r, (0, 0, 0, 0), (0, math.nan, 0, 0))
    with pytest.raises(IKError, match=r"via at 1\.5 s: .*mm away"):
        make_task(r, (0, 0, 0, 0), (0, 0, 0, 0), [(1.5, (0.5, 0.5, 0.1))])
    with pytest.raises(TaskError, match="no joint 'q9'"):
        make_task(r, (0,), (0,), joints=("q9",))
    with pytest.raises(TaskError, match="outside its limits"):
        make_task(r, (0, 0, 0, 0.5), (0, 0, 0, 0))
    with pytest.raises(TaskError, match=r"\(time, value\) pair"):
        make_task(r, (0, 0, 0, 0), (0, 0, 0, 0), [1.5])


@pytest.mark.parametrize(
    ("vias", "message"),
    [
        ([(0.0, (0, 0, 0))], "strictly inside"),
        ([(5.0, (0, 0, 0))], "strictly inside"),
        ([(1.234, (0, 0, 0))], "not on the dt"),
        ([(1.5, (0, 0, 0)), (1.5, (0, 0, 0))], "strictly increasing"),
    ],
)
def test_via_time_validation(robots, vias, message):
    with pytest.raises(TaskError, match=message):
        make_task(robots["scara"], (0, 0, 0), (0, 0, 0), vias, ("q1", "q2", "q3"))


def test_task_validation_direct(robots):
    r = robots["scara"]
    z = np.zeros(3)
    vias = (Via(2.0, z), Via(1.0, z))
    with pytest.raises(TaskError, match="strictly increasing"):
        Task(r, ("q1", "q2", "q3"), z, z, vias)
    with pytest.raises(TaskError, match="whole number"):
        Task(r, ("q1", "q2", "q3"), z, z, duration=1.005)
    with pytest.raises(TaskError, match="positive"):
        Task(r, ("q1", "q2", "q3"), z, z, dt=0.0)
    with pytest.raises(TaskError, match="repeat"):
        Task(r, ("q1", "q1", "q3"), z, z)
    with pytest.raises(TaskError, match="finite"):
        Via(math.inf, z)
    with pytest.raises(TaskError, match="position needs 3"):
        Via(1.0, z, np.zeros(2))
    with pytest.raises(TaskError, match="expected 4 joint values"):
        Task(r, ("q1", "q2", "q3"), z, z, q_fixed=np.zeros(3))
    t = Task(r, ["q1", "q2", "q3"], z, z, [Via(1.0, z)])  # lists are accepted, stored as tuples
    assert isinstance(t.joints, tuple) and isinstance(t.vias, tuple)
