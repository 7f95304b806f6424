"""Tasks as data: make_task and Task validation (the paper's presets: tests/paper/)."""

import dataclasses
import math

import numpy as np
import pytest
from _robots import erd_urdf_path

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


# ---- arms that are not ours ----------------------------------------------------------------
@pytest.fixture(scope="module")
def panda():
    return load_robot(erd_urdf_path("panda"))


def test_panda_task_plans_the_arm_and_holds_the_fingers(panda):
    from alts_pin import plan

    fingers = {"panda_finger_joint1": 0.03}
    task = make_task(
        panda, (0.3, 0.0, 0.5), (0.4, 0.2, 0.4), [(2.0, (0.35, 0.1, 0.6))], q_fixed=fingers
    )
    assert task.joints == tuple(f"panda_joint{k}" for k in range(1, 8))
    assert np.linalg.norm(panda.position(task.full_q(task.start)) - [0.3, 0, 0.5]) < 1e-6
    assert task.q_fixed[7:].tolist() == [0.03, 0.03]  # finger 2 follows finger 1
    res = plan(task, "ilwr-pi2", seed=0, updates=1)
    Q = task.full_q(res.q)  # the trajectory's full configurations, as the viewer takes them
    assert np.all(Q[:, 7] == 0.03) and np.array_equal(Q[:, 8], Q[:, 7])
    assert np.allclose(panda.positions(Q), res.ee_path, atol=1e-12)


def test_a_mimic_joint_cannot_be_planned(panda):
    with pytest.raises(TaskError, match="'panda_finger_joint2' mimics 'panda_finger_joint1'"):
        make_task(panda, (0.0,), (0.01,), joints=["panda_finger_joint2"])
    with pytest.raises(TaskError, match="mimics"):
        Task(panda, ("panda_finger_joint2",), (0.0,), (0.01,))


def test_continuous_joints_planned_as_angles():
    from alts_pin import plan

    kinova = load_robot(erd_urdf_path("kinova"))
    assert kinova.continuous.sum() == 3 and kinova.default_joints == kinova.joint_names
    start = kinova.middle()
    goal = start + np.array([0.8, 0.3, -0.3, 0.5, 0.2, -0.6])  # joint 1 beyond ±π: an angle
    via = kinova.position(0.5 * (start + goal))
    task = make_task(kinova, start, goal, [(2.5, via)])
    assert np.linalg.norm(kinova.position(task.full_q(task.vias[0].q)) - via) < 1e-6
    res = plan(task, "ilwr-pi2", seed=0, updates=1)
    assert res.q.shape == (501, 6) and np.isfinite(res.q).all()
    assert res.q[-1] == pytest.approx(goal, abs=1e-3)


def test_seed_is_the_first_start_then_a_fallback(robots, monkeypatch):
    r = robots["scara"]
    calls = []
    real = type(r).ik

    def spy(self, target, q0=None, rng=None, **kw):
        calls.append((np.array(q0), [np.array(s) for s in kw.get("seeds", ())]))
        return real(self, target, q0, rng, **kw)

    monkeypatch.setattr(type(r), "ik", spy)
    joints = ("q1", "q2")
    pts = [(1.0, (-0.05, 0.15, 0.1)), (2.0, (-0.1, 0.1, 0.1))]
    make_task(r, (0.0, 0.1), (0.7, 1.2), pts, joints, seed={"q2": 0.5}, q_fixed={"q4": 0.0})
    (q0_a, seeds_a), (q0_b, seeds_b) = calls
    assert q0_b[:2] == pytest.approx(r.ik((-0.05, 0.15, 0.1), q0_a, joints=joints)[:2])
    assert q0_a.tolist() == [0.0, 0.5, 0.0, 0.0]  # the seed's planned values, q_fixed's others
    assert [s.tolist() for s in seeds_a] == [[0.0, 0.1, 0.0, 0.0]]  # then the previous point
    assert [s.tolist() for s in seeds_b] == [[0.0, 0.5, 0.0, 0.0]]  # later: the seed next
    with pytest.raises(
        TaskError, match=r"IK seed: expected 2 planned \(q1, q2\) or 4 joint values"
    ):
        make_task(r, (0.0, 0.1), (0.7, 1.2), pts, joints, seed=(0.1, 0.2, 0.3))
    with pytest.raises(TaskError, match=r"q_fixed: scara has no joint 'q5'"):
        make_task(r, (0.0, 0.1), (0.7, 1.2), pts, joints, q_fixed={"q5": 0.0})


def test_paper_tasks_only_for_the_builtin_robots(tmp_path):
    from alts_pin.urdfgen import scara_urdf

    p = tmp_path / "scara.urdf"
    p.write_text(scara_urdf())  # the very same arm, <robot name="scara">, but a user's file
    mine = load_robot(p)
    assert mine.name == "scara" and mine.builtin is None
    with pytest.raises(TaskError, match=r"no task for robot 'scara' \(a URDF file\)"):
        paper_task(mine)
