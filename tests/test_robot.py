"""Robot: FK against the paper's equations, Jacobians, IK round trips, validation, geometry."""

import math

import numpy as np
import pinocchio as pin
import pytest
from _robots import erd_urdf_path

from alts_pin import IKError, TaskError, load_robot

L = 0.10


@pytest.fixture(scope="module")
def robots():
    return {name: load_robot(name) for name in ("ur5", "scara", "planar10")}


def _eq30(q):
    q1, q2 = q[0], q[1]
    return np.array(
        [-L * math.sin(q1) - L * math.sin(q1 + q2), L * math.cos(q1) + L * math.cos(q1 + q2), L]
    )


def test_scara_fk_matches_eq30(robots):
    r, rng = robots["scara"], np.random.default_rng(3)
    for _ in range(50):
        q = r.random_q(rng)
        q[3] = 0.0  # eq. (30) is the q4 = 0 plane
        assert np.abs(r.position(q) - _eq30(q)).max() < 1e-12
        q[3] = rng.uniform(-0.1, 0.1)  # the prismatic joint moves the tool along z
        assert np.abs(r.position(q) - (_eq30(q) + np.array([0, 0, q[3]]))).max() < 1e-12


def test_planar10_fk_matches_eq32(robots):
    r, rng = robots["planar10"], np.random.default_rng(4)
    for _ in range(50):
        q = r.random_q(rng)
        c = np.cumsum(q)
        expected = [L * np.cos(c).sum(), L * np.sin(c).sum(), 0.0]
        assert np.abs(r.position(q) - expected).max() < 1e-12


def test_ur5_zero_pose_in_base_and_world(robots):
    r = robots["ur5"]
    q = np.zeros(6)
    base = r.frame_placement("base", q)
    in_base = base.actInv(r.fk(q)).translation * 1e3
    assert in_base == pytest.approx([-817.25, -191.45, -5.49], abs=0.01)
    assert r.position(q) * 1e3 == pytest.approx([817.25, 191.45, -5.49], abs=0.01)
    # `base` is the world turned π about z: (x, y, z) in base is (-x, -y, z) in the world.
    assert base.rotation == pytest.approx(np.diag([-1.0, -1.0, 1.0]), abs=1e-12)


def test_fk_returns_copies(robots):
    r = robots["scara"]
    M = r.fk(np.zeros(4))
    r.fk(np.ones(4) * 0.1)
    assert M.translation == pytest.approx([0, 0.2, 0.1], abs=1e-12)


def test_positions_batch(robots):
    r = robots["planar10"]
    Q = r.random_q(np.random.default_rng(5))[None, :] * np.linspace(0, 1, 7)[:, None]
    P = r.positions(Q)
    assert P.shape == (7, 3)
    assert np.allclose(P, [r.position(q) for q in Q], atol=0)
    with pytest.raises(TaskError):
        r.positions(Q[0])


@pytest.mark.parametrize("name", ["ur5", "scara", "planar10"])
def test_jacobian_matches_finite_differences(robots, name):
    r = robots[name]
    q = r.random_q(np.random.default_rng(6))
    J = r.jacobian(q)
    assert J.shape == (6, r.nq)
    h = 1e-6
    for k in range(r.nq):
        dq = np.zeros(r.nq)
        dq[k] = h
        fd = (r.position(q + dq) - r.position(q - dq)) / (2 * h)
        assert np.abs(J[:3, k] - fd).max() < 1e-7
    # The angular part (world axes): the planar robots turn about z only.
    if name != "ur5":
        assert np.allclose(J[3:5], 0.0) and np.allclose(J[5, r.revolute], 1.0)


@pytest.mark.parametrize("name", ["ur5", "scara", "planar10"])
def test_ik_position_round_trip(robots, name):
    r, rng = robots[name], np.random.default_rng(7)
    for i in range(20):
        q = r.random_q(rng)
        target = r.position(q)
        sol = r.ik(target, rng=np.random.default_rng(i))
        assert np.linalg.norm(r.position(sol) - target) < 1e-6
        assert np.all(sol >= r.lower) and np.all(sol <= r.upper)


def test_ik_se3_round_trip_ur5(robots):
    r, rng = robots["ur5"], np.random.default_rng(8)
    for i in range(10):
        M = r.fk(r.random_q(rng))
        sol = r.ik(M, rng=np.random.default_rng(i))
        got = r.fk(sol)
        assert np.linalg.norm(got.translation - M.translation) < 1e-6
        assert np.linalg.norm(pin.log3(got.rotation.T @ M.rotation)) < 1e-6


def test_ik_stays_near_seed_and_wraps_into_limits(robots):
    r = robots["planar10"]
    q = np.full(10, 0.2)
    target = r.position(q)
    # A seed 2π away from q: the solution must come back into [-π, π].
    sol = r.ik(target, q + 2 * math.pi)
    assert np.abs(sol - q).max() < 1e-6
    assert np.all(np.abs(sol) <= math.pi)


def test_ik_moves_only_the_given_joints(robots):
    r = robots["scara"]
    seed = np.array([0.1, 0.2, 0.3, 0.05])
    target = r.position([0.4, 0.5, 0.3, 0.05])
    sol = r.ik(target, seed, joints=("q1", "q2"))
    assert sol[2:] == pytest.approx(seed[2:], abs=0)
    assert np.linalg.norm(r.position(sol) - target) < 1e-6


def test_ik_reproducible(robots):
    r = robots["ur5"]
    target = np.array([0.3, 0.3, 0.3])
    a = r.ik(target, rng=np.random.default_rng(1))
    b = r.ik(target, rng=np.random.default_rng(1))
    assert np.array_equal(a, b)


def test_ik_unreachable_says_how_far(robots):
    r = robots["scara"]
    with pytest.raises(IKError, match=r"stayed \d+\.\d+ mm away") as err:
        r.ik([1.0, 0.0, 0.1], restarts=3)
    # The workspace ends 0.2 m from the axis: the best attempt is ~800 mm off.
    far = float(str(err.value).split("stayed ")[1].split(" mm")[0])
    assert 790 < far < 820


def test_check_q(robots):
    r = robots["scara"]
    assert r.check_q([0, 0, 0, 0]).dtype == float
    with pytest.raises(TaskError, match=r"expected 4 joint values .*got 3"):
        r.check_q([0, 0, 0])
    with pytest.raises(TaskError, match=r"finite.*q2 = nan"):
        r.check_q([0, math.nan, 0, 0])
    with pytest.raises(TaskError, match="finite"):
        r.fk([0, 0, math.inf, 0])


def test_visual_model_is_lazy_and_cached(robots):
    r = load_robot("planar10")
    assert "visual_model" not in r.__dict__
    v = r.visual_model
    assert v.ngeoms > 0 and r.visual_model is v


# ---- arms that are not ours: example-robot-data's URDFs (shipped with the package) ------
ARM = tuple(f"panda_joint{k}" for k in range(1, 8))


@pytest.fixture(scope="module")
def panda():
    return load_robot(erd_urdf_path("panda"))


@pytest.fixture(scope="module")
def kinova():
    return load_robot(erd_urdf_path("kinova"))


def test_panda_defaults_are_the_hand_tcp_and_the_arm(panda):
    assert panda.frame == "panda_hand_tcp" and panda.builtin is None
    assert panda.default_joints == ARM
    # One value per URDF joint, the mimic finger included: Pinocchio's q is the same here.
    assert panda.nq == panda.model.nq == 9
    assert panda.joint_names[7:] == ("panda_finger_joint1", "panda_finger_joint2")
    assert [(m.joint, m.master, m.multiplier, m.offset) for m in panda.mimic] == [
        ("panda_finger_joint2", "panda_finger_joint1", 1.0, 0.0)
    ]
    assert panda.free_joints == (*ARM, "panda_finger_joint1")


def test_panda_reaches_a_reachable_point_with_the_fingers_held(panda):
    held = panda.posture({"panda_finger_joint1": 0.02})
    q = panda.ik([0.3, 0.0, 0.5], held, joints=panda.default_joints)
    assert np.linalg.norm(panda.position(q) - [0.3, 0.0, 0.5]) < 1e-6
    assert q[7] == q[8] == 0.02  # the fingers stayed where they were held
    assert np.all(q >= panda.lower) and np.all(q <= panda.upper)


def test_mimic_finger_follows_its_master(panda):
    q = panda.full_configurations(["panda_finger_joint1"], [0.03])
    assert q[8] == 0.03  # finger 2 mimics finger 1 (multiplier 1, offset 0)
    left = panda.frame_placement("panda_leftfinger", q).translation
    right = panda.frame_placement("panda_rightfinger", q).translation
    assert np.linalg.norm(left - right) == pytest.approx(0.06, abs=1e-9)
    # A value given for the mimic joint itself is overridden by its master's.
    bad = q.copy()
    bad[8] = 0.0
    assert panda.fk(bad).translation == pytest.approx(panda.fk(q).translation, abs=0)
    assert panda.frame_placement("panda_rightfinger", bad).translation == pytest.approx(right)
    with pytest.raises(TaskError, match=r"mimics 'panda_finger_joint1'.*plan"):
        panda.ik([0.3, 0, 0.5], joints=["panda_finger_joint2"])


def test_mimic_counts_in_the_masters_jacobian_column_and_ik():
    finger = load_robot(erd_urdf_path("panda"), frame="panda_rightfinger")
    q = finger.posture({"panda_finger_joint1": 0.01})
    J = finger.jacobian(q)
    k = finger.joint_names.index("panda_finger_joint1")
    h = 1e-6
    dq = np.zeros(finger.nq)
    dq[k] = h
    fd = (finger.position(q + dq) - finger.position(q - dq)) / (2 * h)
    assert np.abs(J[:3, k] - fd).max() < 1e-8 and np.linalg.norm(fd) == pytest.approx(1.0)
    assert np.all(J[:, k + 1] == 0)  # the mimic joint has no motion of its own
    # IK moving the master alone moves the mimic finger to the target.
    target = finger.position(finger.posture({"panda_finger_joint1": 0.035}))
    sol = finger.ik(target, q, joints=["panda_finger_joint1"])
    assert sol[k] == pytest.approx(0.035, abs=1e-8) and sol[k + 1] == sol[k]


MIMIC_ARM = """<robot name="mimic3">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="l3"/><link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.2 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.2 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/>
    <mimic joint="j2" multiplier="-0.5" offset="0.1"/></joint>
  <joint name="tip" type="fixed"><parent link="l3"/><child link="tool"/>
    <origin xyz="0.1 0 0"/></joint>
</robot>
"""


def test_a_joint_that_mimics_another_inside_the_arm(tmp_path):
    p = tmp_path / "mimic3.urdf"
    p.write_text(MIMIC_ARM)
    r = load_robot(p)
    assert (r.frame, r.default_joints) == ("tool", ("j1", "j2"))  # j3 follows j2: not planned
    q = r.full_configurations(["j1", "j2"], [0.3, 0.8])
    assert q[2] == pytest.approx(-0.5 * 0.8 + 0.1)
    a1, a2, a3 = 0.3, 0.3 + 0.8, 0.3 + 0.8 + q[2]
    expected = [
        0.2 * math.cos(a1) + 0.2 * math.cos(a2) + 0.1 * math.cos(a3),
        0.2 * math.sin(a1) + 0.2 * math.sin(a2) + 0.1 * math.sin(a3),
        0.0,
    ]
    assert r.position(q) == pytest.approx(expected, abs=1e-12)
    sol = r.ik(r.position(q) + np.array([0.01, -0.02, 0]), q)
    assert sol[2] == pytest.approx(-0.5 * sol[1] + 0.1, abs=1e-15)
    assert np.linalg.norm(r.position(sol) - r.position(q) - [0.01, -0.02, 0]) < 1e-6


def test_kinova_continuous_joints_are_angles(kinova):
    r = kinova
    assert r.model.nq == 9 and r.nq == 6  # three continuous joints: (cos, sin) in Pinocchio
    cont = [n for n, c in zip(r.joint_names, r.continuous, strict=True) if c]
    assert cont == ["j2s6s200_joint_1", "j2s6s200_joint_4", "j2s6s200_joint_6"]
    assert np.all(np.isinf(r.lower[r.continuous])) and np.all(r.revolute)
    assert r.default_joints == r.joint_names and r.frame == "j2s6s200_end_effector"
    q = r.random_q(np.random.default_rng(0))
    qm = r.model_q(q)
    assert qm.shape == (9,) and r.angles(qm) == pytest.approx(q, abs=1e-12)
    pin.framesForwardKinematics(r.model, r.data, qm)
    assert r.position(q) == pytest.approx(r.data.oMf[r.frame_id].translation, abs=1e-15)
    # A continuous joint's angle is a plain angle: 2π later, the same place.
    turned = q + 2 * math.pi * r.continuous
    assert r.position(turned) == pytest.approx(r.position(q), abs=1e-12)
    J = r.jacobian(q)
    h = 1e-6
    for k in range(r.nq):
        dq = np.zeros(r.nq)
        dq[k] = h
        fd = (r.position(q + dq) - r.position(q - dq)) / (2 * h)
        assert np.abs(J[:3, k] - fd).max() < 1e-7
    sol = r.ik(r.position(q), rng=np.random.default_rng(1))
    assert np.linalg.norm(r.position(sol) - r.position(q)) < 1e-6


def test_continuous_joints_off_the_chain_are_held():
    tiago = load_robot(erd_urdf_path("tiago"))
    wheels = ["wheel_left_joint", "wheel_right_joint"]
    assert tiago.continuous[tiago.joint_indices(wheels)].all()
    # the 7 arm joints; the torso (0.07 m/s, far slower than the arm) is held too (chains.py)
    assert tiago.default_joints == tuple(f"arm_{k}_joint" for k in range(1, 8))
    assert not set(wheels) & set(tiago.default_joints)
    assert tiago.frame == "hand_tool_link"


def test_a_name_shared_by_a_link_and_a_joint_is_the_link():
    z1 = load_robot(erd_urdf_path("z1"), frame="gripperStator")
    assert z1.model.frames[z1.frame_id].type == pin.FrameType.BODY
    assert load_robot(erd_urdf_path("z1")).frame == "gripperStator"  # the default, too
    p = z1.frame_placement("gripperStator", np.zeros(z1.nq))
    assert np.allclose(p.translation, z1.position(np.zeros(z1.nq)))


# ---- IK: seeds and failures --------------------------------------------------------------
def test_ik_tries_the_given_seeds_after_its_start(robots):
    r = robots["scara"]
    # From the stretched arm (q = 0) a point straight inwards gives no gradient: DLS stalls.
    target = [0.0, 0.15, 0.1]
    with pytest.raises(IKError, match=r"within the .* mm its chain reaches"):
        r.ik(target, np.zeros(4), restarts=0)
    sol = r.ik(target, np.zeros(4), restarts=0, seeds=[(0.0, 1.0, 0.0, 0.0)])
    assert np.linalg.norm(r.position(sol) - target) < 1e-6


def test_ik_starts_from_the_seed_the_postures_neutral_middle_then_random(tmp_path, monkeypatch):
    import alts_pin.ik as ik_mod

    p = tmp_path / "mimic3.urdf"
    p.write_text(MIMIC_ARM.replace('lower="-3" upper="3"', 'lower="0.5" upper="3"', 2))
    r = load_robot(p)
    assert r.neutral()[:2] == pytest.approx([0.5, 0.5])  # 0 clipped into the limits
    assert r.middle()[:2] == pytest.approx([1.75, 1.75])
    starts = []

    def stall(robot, q, *args):  # record each start, never converge
        starts.append(q[:2].copy())
        return q

    monkeypatch.setattr(ik_mod, "_dls", stall)
    with pytest.raises(IKError, match="best of 6 attempts"):
        r.ik([0.1, 0.1, 0.0], [1.0, 1.0, 0.0], seeds=[[2.0, 2.5, 0.0]], restarts=2)
    assert np.allclose(starts[:4], [[1, 1], [2, 2.5], [0.5, 0.5], [1.75, 1.75]])
    assert len(starts) == 6 and all(0.5 <= x <= 3 for s in starts[4:] for x in s)


def test_ik_failure_says_outside_the_workspace_or_within_limits(robots):
    r = robots["scara"]
    with pytest.raises(IKError, match=r"outside the workspace: 1000\.0 mm from q1, farther "):
        r.ik([1.0, 0.0, 0.1], restarts=3)
    # q1 alone sweeps a circle of 200 mm: a point 150 mm from the axis is within its reach.
    with pytest.raises(IKError, match="no configuration within the joint limits reaches"):
        r.ik([0.0, 0.15, 0.1], joints=["q1"], restarts=3)
