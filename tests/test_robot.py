"""Robot: FK against the paper's equations, Jacobians, IK round trips, validation, geometry."""

import math

import numpy as np
import pinocchio as pin
import pytest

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
