"""The clearance functions of the cost: signed distances of the robot's capsules to obstacles and
to each other, batched, and their Jacobians; which pairs they look at, and why others not."""

import coal
import numpy as np
import pinocchio as pin
import pytest

import alts_pin as ap
from alts_pin.clearance import Clearance
from alts_pin.collision_scene import pair_indices, scene_geometry
from alts_pin.errors import TaskError
from alts_pin.obstacles import parse_obstacle
from alts_pin.proximity import CapsulePairs
from alts_pin.urdfgen import planar_urdf

OBSTACLES = (
    parse_obstacle("sphere:0.3,0.3,0.3,0.05"),
    parse_obstacle("box:0.0,0.45,0.25,0.2,0.1,0.3,0.2,0.1,0.3"),
    parse_obstacle("bar=capsule:-0.3,0.2,0.4,0.03,0.4,1.2,0.3,0"),
)


@pytest.fixture(scope="module")
def ur5():
    robot = ap.load_robot("ur5")
    task = ap.paper_task(robot, via=1.5)
    return robot, task, Clearance(robot, task.joints, task.q_fixed, OBSTACLES)


def _configurations(task, n, seed):
    return task.start + np.random.default_rng(seed).normal(size=(n, len(task.joints))) * 0.8


def _coal_capsule_distance(cl, q):
    """Each pair's distance from coal, on the same capsules placed by Pinocchio."""
    robot = cl.robot
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, robot.model_q(cl.kin.q_fixed if q is None else q))
    caps = {c.geometry: c for c in cl.capsules}

    def capsule(c):
        M = data.oMi[c.joint]
        a, b = M.act(c.a), M.act(c.b)
        axis = b - a
        length = float(np.linalg.norm(axis))
        R = np.eye(3)
        if length > 0:
            R = pin.Quaternion.FromTwoVectors(np.array([0, 0, 1.0]), axis / length).matrix()
        return coal.Capsule(c.radius, length), coal.Transform3s(R, 0.5 * (a + b))

    out = []
    for p in cl.pairs:
        s1, T1 = capsule(caps[p.geometry])
        if p.is_self:
            s2, T2 = capsule(caps[p.other_geometry])
        else:
            o = OBSTACLES[p.obstacle]
            s2, T2 = o.geometry(), coal.Transform3s(o.rotation, np.array(o.position))
        out.append(coal.distance(s1, T1, s2, T2, coal.DistanceRequest(), coal.DistanceResult()))
    return np.array(out)


def test_distances_are_coals_below_the_margin_and_bounds_above(ur5):
    robot, task, cl = ur5
    assert cl.margin == 0.03 and len(cl.pairs) > 20
    Q = _configurations(task, 40, 0)
    d = cl.distances(Q)
    assert d.shape == (40, len(cl.pairs))
    near = 0
    for b in range(len(Q)):
        full = robot.full_configurations(task.joints, Q[b], task.q_fixed)
        expected = _coal_capsule_distance(cl, full)
        close = expected < cl.margin
        near += close.sum()
        apart = expected > 1e-6  # coal's depth of overlapping shapes is not ours for boxes
        np.testing.assert_allclose(d[b][close & apart], expected[close & apart], atol=1e-9)
        assert (d[b][~close] >= cl.margin).all()  # far pairs: a bound, still past the margin
        assert (d[b][apart] <= expected[apart] + 1e-9).all()  # never above the capsules'
        # in overlap: the deepest point's depth, continuous through contact, less than coal's
        assert (d[b][~apart] < 0).all() and (d[b][~apart] >= expected[~apart] - 1e-9).all()
    assert near > 20  # the sample does come close
    # the exact check's broad phase: a lower bound everywhere, overlaps too
    strict = CapsulePairs(cl.kin, cl.capsules, OBSTACLES, cl.capsule_pairs.triples, strict=True)
    assert strict.pairs == cl.pairs
    bound = strict.evaluate(Q, jacobian=False)[0]
    for b in range(len(Q)):
        full = robot.full_configurations(task.joints, Q[b], task.q_fixed)
        assert (bound[b] <= _coal_capsule_distance(cl, full) + 1e-9).all()


def test_capsule_distances_never_exceed_the_collision_geometry(ur5):
    robot, task, cl = ur5
    meshes = robot.collision_model
    gm = scene_geometry(meshes, OBSTACLES, pair_indices(meshes, cl.pairs))
    gd, data = pin.GeometryData(gm), robot.model.createData()
    Q = _configurations(task, 6, 1)
    d = cl.distances(Q)
    for b in range(len(Q)):
        qm = robot.model_q(robot.full_configurations(task.joints, Q[b], task.q_fixed))
        pin.computeDistances(robot.model, data, gm, gd, qm)
        mesh = np.array([r.min_distance for r in gd.distanceResults])
        assert (d[b] <= mesh + 1e-9).all()


def test_jacobians_are_the_distances_derivatives(ur5):
    _, task, cl = ur5
    Q = _configurations(task, 30, 2)
    d, J = cl.evaluate(Q)
    assert J.shape == (30, len(cl.pairs), len(task.joints))
    np.testing.assert_array_equal(d, cl.distances(Q))
    np.testing.assert_array_equal(J, cl.jacobians(Q))
    h = 1e-6
    fd = np.empty_like(J)
    for k in range(len(task.joints)):
        step = np.zeros(len(task.joints))
        step[k] = h
        fd[..., k] = (cl.distances(Q + step) - cl.distances(Q - step)) / (2 * h)
    # Away from overlaps (where the depth in a box has kinks) and from the margin's switch
    # between exact values and bounds, the derivative is exact.
    smooth = (d > 1e-3) & (np.abs(d - cl.margin) > 1e-3)
    err = np.abs(J - fd)[smooth]
    assert smooth.sum() > 500 and np.quantile(err, 0.99) < 1e-6 and err.max() < 1e-4


def test_batches_of_any_shape_and_the_shared_data_untouched(ur5):
    robot, task, cl = ur5
    before = [np.array(M.homogeneous) for M in robot.data.oMi]
    Q = _configurations(task, 24, 3)
    d = cl.distances(Q.reshape(4, 6, -1))
    assert d.shape == (4, 6, len(cl.pairs))
    np.testing.assert_array_equal(d.reshape(24, -1), cl.distances(Q))
    assert cl.jacobians(Q[0]).shape == (len(cl.pairs), len(task.joints))
    assert all(
        np.array_equal(a, np.array(M.homogeneous))
        for a, M in zip(before, robot.data.oMi, strict=True)
    )
    with pytest.raises(TaskError, match=r"expected finite planned-joint values \(\.\.\., 6\)"):
        cl.distances(Q[:, :5])


def test_pairs_are_filtered_like_an_srdf(ur5):
    robot, task, cl = ur5
    reasons = {(p.link, p.other): why for p, why in cl.skipped}
    assert reasons[("base_link", "obstacle 1")] == "no relative motion"
    assert reasons[("base_link", "shoulder_link")] == "adjacent"
    assert reasons[("wrist_2_link", "ee_link")] == "adjacent"  # ee_link is fixed on wrist 3
    assert reasons[("wrist_3_link", "ee_link")] == "no relative motion"
    assert reasons[("base_link", "upper_arm_link")].startswith("in contact at the reference")
    labels = {p.label for p in cl.pairs}
    assert "link forearm_link with obstacle 2" in labels
    assert "link upper_arm_link with link wrist_1_link" in labels
    assert "link forearm_link with obstacle 3 (bar)" in labels
    # An obstacle beyond the arm's reach is skipped, and self pairs go with self_collision.
    far = parse_obstacle("sphere:3,0,0,0.1")
    alone = Clearance(robot, task.joints, task.q_fixed, (far,), self_collision=False)
    assert alone.pairs == () and {w for _, w in alone.skipped} == {
        "out of reach",
        "no relative motion",
    }
    assert Clearance(robot, task.joints, task.q_fixed, (far,), margin=3.0).pairs != ()


def test_planned_joints_and_held_values_decide_what_moves():
    robot = ap.load_robot("planar10")
    q_fixed = np.full(10, 0.3)  # the first eight joints held bent; q9, q10 planned
    cl = Clearance(robot, ("q9", "q10"), q_fixed, ())
    moved = {"link9", "link10", "ee"}
    assert cl.pairs and all({p.link, p.other} & moved for p in cl.pairs)
    held = [{p.link, p.other} for p, why in cl.skipped if why == "no relative motion"]
    assert held and all(pair <= moved or not pair & moved for pair in held)  # moved together
    assert {"link10", "ee"} in held
    assert ("link8", "link10") in {(p.link, p.other) for p in cl.pairs}
    # the held values are where the robot is: straight (q = 0) the tip is 1 m out, bent not
    tip = cl.kin.placements(np.zeros((1, 2))).origin(10)[0]
    assert np.linalg.norm(tip) < 0.9


def test_without_collision_geometry(tmp_path):
    text = planar_urdf(3, 0.2).replace("<collision>", "<!--").replace("</collision>", "-->")
    path = tmp_path / "bare.urdf"
    path.write_text(text)
    robot = ap.load_robot(path)
    assert robot.collision_model.ngeoms == 0 and robot.visual_model.ngeoms > 0
    cl = Clearance(robot, robot.default_joints)
    assert cl.pairs == () and cl.distances(np.zeros((5, 3))).shape == (5, 0)
    with pytest.raises(TaskError, match=r"planar3 has no collision geometry"):
        Clearance(robot, robot.default_joints, None, (parse_obstacle("sphere:0,0,0,1"),))
    with pytest.raises(TaskError, match="margin must be zero or more"):
        Clearance(robot, robot.default_joints, margin=-0.01)
