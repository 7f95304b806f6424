"""The paper's tasks as data, make_task, and Task validation."""

import dataclasses
import math

import numpy as np
import pytest

from alts_pin import IKError, Task, TaskError, Via, load_robot, make_task, paper_task

UR5_MM = {  # the paper's points of tool0, in the URDF's base frame
    "start": (83.88, -175.09, 601.31),
    "landmark": (-325.92, -552.71, 231.54),
    "goal": (91.23, -630.98, -296.22),
}


def _world(mm):
    x, y, z = mm
    return np.array([-x, -y, z]) / 1000.0  # base = world turned π about z


@pytest.fixture(scope="module")
def robots():
    return {name: load_robot(name) for name in ("ur5", "scara", "planar10")}


def test_scara_one_via(robots):
    r = robots["scara"]
    t = paper_task(r)
    assert t.joints == ("q1", "q2", "q3")
    assert t.start.tolist() == [0, 0, 0] and t.goal.tolist() == [0.7068, 1.17964, 0]
    assert (t.duration, t.dt, t.n_steps) == (5.0, 0.01, 500)
    (via,) = t.vias
    assert via.t == 1.5 and via.q.tolist() == [0.0, 0.6435, 0.0]
    assert via.position == pytest.approx([-0.06, 0.18, 0.10], abs=1e-4)  # the paper's cm point
    assert t.q_fixed.tolist() == [0, 0, 0, 0]  # q4 held at 0
    assert r.position(t.full_q(t.goal)) == pytest.approx([-0.16, 0.045, 0.10], abs=1e-4)
    # The paper says the start is (0, 10, 10) cm; eq. (30) at q = 0 gives (0, 20, 10) cm.
    assert r.position(t.full_q(t.start)) == pytest.approx([0, 0.2, 0.1], abs=1e-12)


def test_scara_two_via_and_times(robots):
    t = paper_task(robots["scara"], two_via=True)
    assert [v.t for v in t.vias] == [1.15, 1.60]
    assert [v.q.tolist() for v in t.vias] == [[0.5, 0.2, 0.0], [0.2, 0.8, 0.0]]
    assert t.via_steps == (115, 160)
    t2 = paper_task(robots["scara"], via=(1.2, 1.7), two_via=True)
    assert [v.t for v in t2.vias] == [1.2, 1.7]
    with pytest.raises(TaskError, match="two via times"):
        paper_task(robots["scara"], via=1.3, two_via=True)
    several = paper_task(robots["scara"], via=(1.25, 1.95))
    assert [v.t for v in several.vias] == [1.25, 1.95]
    assert all(v.q.tolist() == [0.0, 0.6435, 0.0] for v in several.vias)


def test_planar10_tasks(robots):
    r = robots["planar10"]
    one = paper_task(r, via=1.0)
    assert one.start.tolist() == [0] * 10 and one.goal.tolist() == [0.5] * 10
    assert one.vias[0].q.tolist() == [0.3, 0.2, 0.4, 0.2, 0.1, 0.2, 0.2, 0.2, 0.2, 0.2]
    two = paper_task(r, two_via=True)
    points = ([0.2541, 0.8224, 0.0], [-0.05281, 0.6654, 0.0])  # the paper's dm, in metres
    for v, p in zip(two.vias, points, strict=True):
        assert np.linalg.norm(r.position(two.full_q(v.q)) - p) < 1e-6
        assert v.position == pytest.approx(p, abs=0)
    # Redundant arm: DLS from the one-via posture stays near it, smooth and within (0, 0.5].
    q1, q2 = (v.q for v in two.vias)
    assert np.abs(q1 - one.vias[0].q).max() < 0.05
    assert np.abs(q2 - q1).max() < 0.2
    assert np.all((q1 > 0) & (q1 < 0.5)) and np.all((q2 > 0) & (q2 < 0.5))


def test_ur5_task_hits_the_three_points(robots):
    r = robots["ur5"]
    t = paper_task(r)
    assert t.joints == r.joint_names
    (via,) = t.vias
    assert np.linalg.norm(r.position(t.start) - _world(UR5_MM["start"])) < 1e-6
    assert np.linalg.norm(r.position(via.q) - _world(UR5_MM["landmark"])) < 1e-6
    assert np.linalg.norm(r.position(t.goal) - _world(UR5_MM["goal"])) < 1e-6
    # The URDF turns base by -3.14159265359, not exactly π: 1e-13 m apart.
    assert via.position == pytest.approx(_world(UR5_MM["landmark"]), abs=1e-12)
    # One branch: consecutive points are close in joint space.
    assert np.abs(via.q - t.start).max() < 1.5 and np.abs(t.goal - via.q).max() < 1.5


def test_same_seed_same_task(robots):
    r = robots["ur5"]
    a = paper_task(r, rng=np.random.default_rng(5))
    b = paper_task(r, rng=np.random.default_rng(5))
    assert a == b
    assert paper_task(robots["planar10"], two_via=True) == paper_task("planar10", two_via=True)


def test_paper_task_errors(robots, tmp_path):
    with pytest.raises(TaskError, match="no two-via task for ur5"):
        paper_task(robots["ur5"], two_via=True)
    with pytest.raises(TaskError, match="positions of tool0"):
        paper_task(load_robot("ur5", frame="wrist_3_link"))
    from alts_pin.urdfgen import planar_urdf

    p = tmp_path / "p3.urdf"
    p.write_text(planar_urdf(3))
    with pytest.raises(TaskError, match="no task for robot 'planar3'"):
        paper_task(load_robot(p))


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
