"""load_robot, FK against the paper's equations, Jacobians, IK round trips, load errors."""

import math

import numpy as np
import pinocchio as pin
import pytest

import alts_pin.robot as robot_mod
from alts_pin import IKError, RobotError, TaskError, load_robot
from alts_pin.urdfgen import planar_urdf

L = 0.10


@pytest.fixture(scope="module")
def robots():
    return {name: load_robot(name) for name in ("ur5", "scara", "planar10")}


def test_known_robots(robots):
    ur5, scara, planar = robots["ur5"], robots["scara"], robots["planar10"]
    assert (ur5.nq, ur5.frame) == (6, "tool0")
    assert ur5.joint_names[0] == "shoulder_pan_joint"
    assert (scara.nq, scara.frame, scara.joint_names) == (4, "ee", ("q1", "q2", "q3", "q4"))
    assert (planar.nq, planar.frame) == (10, "ee")
    assert planar.joint_names == tuple(f"q{k}" for k in range(1, 11))
    for r in robots.values():
        assert r.lower.shape == r.upper.shape == r.velocity_limit.shape == (r.nq,)
        assert np.all(r.lower < r.upper) and np.all(r.velocity_limit > 0)
        assert r.model.getFrameId(r.frame) == r.frame_id
    assert scara.revolute.tolist() == [True, True, True, False]
    assert (scara.lower[3], scara.upper[3]) == (-0.1, 0.1)


def test_name_is_case_insensitive():
    assert load_robot("SCARA").name == "scara"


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


# ---- load errors -------------------------------------------------------------------------
def test_unknown_name_lists_known():
    with pytest.raises(RobotError, match=r"unknown robot 'ur6'.*ur5, scara, planar10"):
        load_robot("ur6")


def test_missing_file(tmp_path):
    with pytest.raises(RobotError, match="URDF file not found"):
        load_robot(tmp_path / "nope.urdf")
    with pytest.raises(RobotError, match="not a URDF file"):
        load_robot(tmp_path)


def test_malformed_xml(tmp_path, capfd):
    p = tmp_path / "bad.urdf"
    p.write_text('<robot name="x"><link name="a"')
    with pytest.raises(RobotError, match="not well-formed XML"):
        load_robot(p)
    p.write_text("<sdf/>")
    with pytest.raises(RobotError, match="root element is <sdf>"):
        load_robot(p)


def test_invalid_urdf_reason_and_no_c_stderr(tmp_path, capfd):
    p = tmp_path / "nolimits.urdf"
    p.write_text(
        '<robot name="x"><link name="a"/><link name="b"/>'
        '<joint name="j" type="revolute"><parent link="a"/><child link="b"/></joint></robot>'
    )
    with pytest.raises(RobotError, match="does not specify limits"):
        load_robot(p)
    assert capfd.readouterr().err == ""  # urdfdom's C-level messages were captured


def test_continuous_joint_rejected(tmp_path):
    p = tmp_path / "cont.urdf"
    p.write_text(
        '<robot name="c"><link name="a"/><link name="b"/>'
        '<joint name="j" type="continuous"><parent link="a"/><child link="b"/>'
        '<axis xyz="0 0 1"/></joint></robot>'
    )
    with pytest.raises(RobotError, match=r"nq = 2 but nv = 1.*continuous"):
        load_robot(p)


def test_unknown_frame_lists_frames():
    with pytest.raises(RobotError, match=r"no frame 'hand'.*ee, link4"):
        load_robot("scara", frame="hand")


def test_foreign_urdf_default_frame_and_package_dirs(tmp_path, robots):
    p = tmp_path / "arm" / "urdf" / "three.urdf"
    p.parent.mkdir(parents=True)
    p.write_text(planar_urdf(3, 0.2))
    r = load_robot(p, package_dirs=[tmp_path / "meshes"])
    assert (r.name, r.frame, r.nq) == ("planar3", "ee", 3)
    assert r.package_dirs[0] == str(tmp_path / "meshes")
    assert str(p.parent) in r.package_dirs and str(tmp_path / "arm") in r.package_dirs
    assert r.position(np.zeros(3)) == pytest.approx([0.6, 0, 0], abs=1e-12)
    # The UR5 file itself, loaded as a foreign URDF: the tip of its chain is tool0.
    assert load_robot(robots["ur5"].urdf_path).frame == "tool0"


def test_fallback_to_generator_text(monkeypatch, tmp_path, robots):
    monkeypatch.setattr(robot_mod, "ROBOTS_DIR", tmp_path)  # robots/ not shipped
    r = load_robot("scara")
    assert r.urdf_path is None and r.urdf_xml is not None
    q = np.array([0.3, -0.2, 0.1, 0.05])
    assert r.position(q) == pytest.approx(robots["scara"].position(q), abs=1e-15)
    assert r.visual_model.ngeoms > 0


def test_visual_model_is_lazy_and_cached(robots):
    r = load_robot("planar10")
    assert "visual_model" not in r.__dict__
    v = r.visual_model
    assert v.ngeoms > 0 and r.visual_model is v
