"""The paper's tasks (alts_pin.paper.presets): each robot's points, times and errors."""

import numpy as np
import pytest

from alts_pin import TaskError, load_robot, paper_task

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
