"""The capsules around the collision geometry hold it; the batched kinematics is Pinocchio's; the
closest-point kernels are coal's distances."""

import math

import coal
import numpy as np
import pinocchio as pin
import pytest

import alts_pin as ap
from alts_pin.capsules import fit_capsule, link_capsules
from alts_pin.distance import box_sdf, segment_box, segments_closest
from alts_pin.kinematics import BatchKinematics
from tests._robots import erd_urdf_path


def _segment_distance(points, a, b):
    ab = b - a
    t = np.clip((points - a) @ ab / max(ab @ ab, 1e-300), 0, 1)
    return np.linalg.norm(points - (a + t[:, None] * ab), axis=1)


@pytest.fixture(scope="module")
def ur5():
    return ap.load_robot("ur5")


def test_capsules_hold_every_mesh_vertex(ur5):
    geometry = ur5.collision_model
    caps = link_capsules(ur5.model, geometry)
    assert [c.geometry for c in caps] == [g.name for g in geometry.geometryObjects]
    assert [c.link for c in caps][:3] == ["base_link", "shoulder_link", "upper_arm_link"]
    for c, g in zip(caps, geometry.geometryObjects, strict=True):
        assert c.joint == g.parentJoint
        if isinstance(g.geometry, coal.BVHModelBase):
            v = np.asarray(g.geometry.vertices()) @ np.array(g.placement.rotation).T
            v += np.array(g.placement.translation)
            assert _segment_distance(v, c.a, c.b).max() <= c.radius + 1e-12
            # tight: some vertex touches the capsule's surface
            assert _segment_distance(v, c.a, c.b).max() >= c.radius - 1e-9
    upper = caps[2]  # the UR5's upper arm: a 0.425 m tube of radius ~6 cm with its housings
    assert 0.06 < upper.radius < 0.09 and 0.40 < np.linalg.norm(upper.b - upper.a) < 0.46


def test_capsules_hold_primitive_shapes():
    model = pin.Model()
    geometry = pin.GeometryModel()
    M = pin.SE3(pin.rpy.rpyToMatrix(0.3, -0.2, 1.1), np.array([0.1, 0.2, -0.3]))
    shapes = {
        "box": coal.Box(0.3, 0.1, 0.05),
        "cylinder": coal.Cylinder(0.04, 0.2),
        "cone": coal.Cone(0.05, 0.1),
        "sphere": coal.Sphere(0.07),
        "capsule": coal.Capsule(0.02, 0.3),
    }
    for name, shape in shapes.items():
        geometry.addGeometryObject(pin.GeometryObject(name, 0, M, shape))
    caps = {c.geometry: c for c in link_capsules(model, geometry)}
    rng = np.random.default_rng(0)
    u = rng.uniform(-1, 1, (20000, 3))
    for name, shape in shapes.items():
        c = caps[name]
        # points of the shape, in its frame (surface points matter: they lie farthest)
        if name == "box":
            pts = u * np.array(shape.halfSide)
        elif name in ("cylinder", "cone"):
            ang = rng.uniform(0, 2 * math.pi, len(u))
            h = float(shape.halfLength)
            z = u[:, 2] * h
            r = float(shape.radius) * (1.0 if name == "cylinder" else (h - z) / (2 * h))
            pts = np.column_stack([r * np.cos(ang), r * np.sin(ang), z])
        elif name == "sphere":
            pts = 0.07 * u / np.linalg.norm(u, axis=1, keepdims=True)
        else:
            pts = np.column_stack([np.zeros(len(u)), np.zeros(len(u)), 0.15 * u[:, 2]])
        world = pts @ np.array(M.rotation).T + np.array(M.translation)
        extra = 0.02 if name == "capsule" else 0.0
        assert _segment_distance(world, c.a, c.b).max() <= c.radius - extra + 1e-9, name
    assert caps["sphere"].radius == 0.07 and np.allclose(caps["sphere"].a, caps["sphere"].b)
    assert caps["capsule"].radius == 0.02
    assert np.linalg.norm(caps["capsule"].b - caps["capsule"].a) == pytest.approx(0.3)
    # a cylinder's capsule: its own axis and (nearly) its radius
    assert caps["cylinder"].radius == pytest.approx(0.04, rel=0.01)


def test_fit_capsule_of_points_on_a_segment_and_a_ball():
    rng = np.random.default_rng(1)
    axis = np.array([1.0, 2.0, 2.0]) / 3.0
    s = rng.uniform(-0.5, 0.5, 500)
    ring = rng.normal(size=(500, 3))
    ring -= np.outer(ring @ axis, axis)
    ring *= 0.05 / np.linalg.norm(ring, axis=1, keepdims=True)
    pts = np.outer(s, axis) + ring + [1.0, 0.0, 0.0]
    a, b, r = fit_capsule(pts)
    assert _segment_distance(pts, a, b).max() <= r + 1e-12
    # along the principal axis (the sample's, a few mrad off the tube's): within 10 % of the tube
    assert 0.05 <= r < 0.055 and 0.9 < np.linalg.norm(b - a) <= 1.0
    assert abs((b - a) @ axis) / np.linalg.norm(b - a) > 0.999
    ball = rng.normal(size=(300, 3))
    ball *= 0.1 / np.linalg.norm(ball, axis=1, keepdims=True)
    a, b, r = fit_capsule(ball)
    assert np.linalg.norm(b - a) < 1e-3 and r == pytest.approx(0.1, rel=1e-2)


@pytest.mark.parametrize("name", ["ur5", "scara", "planar10", "panda"])
def test_batched_kinematics_is_pinocchios(name):
    robot = ap.load_robot(erd_urdf_path(name) if name == "panda" else name)
    joints = robot.default_joints
    if name == "panda":  # a prismatic, unaligned joint that a mimic joint follows
        joints = (*joints, "panda_finger_joint1")
    rng = np.random.default_rng(2)
    q_fixed = robot.random_q(rng)
    kin = BatchKinematics(robot, joints, q_fixed)
    Q = rng.uniform(-2, 2, (7, len(joints)))
    if name == "panda":
        Q[:, -1] = rng.uniform(0, 0.04, 7)
    frames = kin.placements(Q)
    data = robot.model.createData()
    for b in range(len(Q)):
        pin.forwardKinematics(
            robot.model, data, robot.model_q(robot.full_configurations(joints, Q[b], q_fixed))
        )
        for j in range(robot.model.njoints):
            np.testing.assert_allclose(frames.rotation(j)[b], data.oMi[j].rotation, atol=1e-12)
            np.testing.assert_allclose(frames.origin(j)[b], data.oMi[j].translation, atol=1e-12)
    # n · ∂x/∂q of points fixed on two frames, against central differences
    body = np.array([robot.model.njoints - 1, 2])
    local = np.array([[0.05, 0.02, 0.1], [0.01, 0.03, -0.02]])
    x = frames.points(body, local)
    n = rng.normal(size=x.shape)
    grad = kin.distance_gradient(frames, x, body, n)
    h = 1e-6
    for d in range(len(joints)):
        step = np.zeros(len(joints))
        step[d] = h
        dx = kin.placements(Q + step).points(body, local) - kin.placements(Q - step).points(
            body, local
        )
        np.testing.assert_allclose(grad[..., d], np.sum(dx * n, axis=0) / (2 * h), atol=1e-8)


def _coal_distance(s1, M1, s2, M2):
    return coal.distance(
        s1,
        coal.Transform3s(M1.rotation, M1.translation),
        s2,
        coal.Transform3s(M2.rotation, M2.translation),
        coal.DistanceRequest(),
        coal.DistanceResult(),
    )


def test_kernels_are_coals_distances():
    rng = np.random.default_rng(3)
    for k in range(150):
        R1 = pin.rpy.rpyToMatrix(*rng.uniform(-3, 3, 3))
        R2 = pin.rpy.rpyToMatrix(*rng.uniform(-3, 3, 3))
        c1, c2 = rng.normal(size=3) * 0.3, rng.normal(size=3) * 0.3
        L1 = 0.0 if k % 5 == 0 else rng.uniform(0, 0.5)  # points too
        L2 = 0.0 if k % 7 == 0 else rng.uniform(0, 0.5)
        r1, r2 = rng.uniform(0.01, 0.1, 2)
        if k % 11 == 0:  # parallel segments
            R2, L2 = R1, L1
        a1, b1 = c1 - R1[:, 2] * L1 / 2, c1 + R1[:, 2] * L1 / 2
        a2, b2 = c2 - R2[:, 2] * L2 / 2, c2 + R2[:, 2] * L2 / 2
        p1, p2 = segments_closest(a1, b1, a2, b2)
        expected = _coal_distance(
            coal.Capsule(r1, L1), pin.SE3(R1, c1), coal.Capsule(r2, L2), pin.SE3(R2, c2)
        )
        assert np.linalg.norm(p1 - p2) - r1 - r2 == pytest.approx(expected, abs=1e-9)
        half = rng.uniform(0.02, 0.3, 3)
        c2 = c2 * (0.2 if k % 3 == 0 else 1.0)  # a third of the boxes straddle the segment
        _, sdf, grad = segment_box(a1, b1, R2, c2, half)
        box = _coal_distance(
            coal.Capsule(r1, L1), pin.SE3(R1, c1), coal.Box(*(2 * half)), pin.SE3(R2, c2)
        )
        if sdf - r1 > 1e-9:
            assert sdf - r1 == pytest.approx(box, abs=1e-9)
        # the deepest point of the segment, exactly: no point of it lies deeper
        t = np.linspace(0, 1, 4001)
        along = R2.T @ (a1[:, None] + t * (b1 - a1)[:, None] - c2[:, None])
        assert sdf <= box_sdf(along, half[:, None])[0].min() + 1e-12
        assert np.linalg.norm(grad) == pytest.approx(1.0)
