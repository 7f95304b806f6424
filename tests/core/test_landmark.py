"""The landmark term (core/landmark.py): log₃ and its Jacobian against Pinocchio's, the
Gauss–Newton residuals' Jacobian against finite differences, the term's value per step."""

import numpy as np
import pinocchio as pin
import pytest

from alts_pin.core.landmark import Landmark, jlog3, log3


def _rotations(rng, n, angle=None):
    axes = rng.normal(size=(n, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angles = rng.uniform(0, np.pi, n) if angle is None else np.full(n, angle)
    return np.array([pin.exp3(a * ax) for a, ax in zip(angles, axes, strict=True)]), angles


@pytest.mark.parametrize("angle", [None, 1e-8, 1e-3, np.pi - 1e-6, np.pi])
def test_log3_is_pinocchios(angle):
    rng = np.random.default_rng(0)
    rots, _ = _rotations(rng, 50, angle)
    ours = log3(rots)
    for r, w in zip(rots, ours, strict=True):
        theirs = pin.log3(r)
        # at π the axis's sign is a convention: the rotation must come back either way
        np.testing.assert_allclose(pin.exp3(w), r, atol=1e-9)
        if np.linalg.norm(theirs) < np.pi - 1e-5:
            np.testing.assert_allclose(w, theirs, atol=1e-9)


def test_jlog3_is_pinocchios():
    rng = np.random.default_rng(1)
    rots, _ = _rotations(rng, 20)
    for r in rots:
        w = pin.log3(r)
        if np.linalg.norm(w) > np.pi - 1e-3:
            continue
        np.testing.assert_allclose(jlog3(w), pin.Jlog3(r), atol=1e-9)


def _planar(q):
    """A 3-link planar arm (links 0.4, 0.3, 0.2 m) turned about z: positions and rotations."""
    c = np.cumsum(q, axis=-1)
    lengths = np.array([0.4, 0.3, 0.2])
    x = (lengths * np.cos(c)).sum(-1)
    y = (lengths * np.sin(c)).sum(-1)
    pos = np.stack([x, y, np.zeros_like(x)], -1)
    rot = np.array([pin.exp3(np.array([0.0, 0.0, a])) for a in c[..., -1].ravel()])
    return pos, rot.reshape(*q.shape[:-1], 3, 3)


def _planar_jacobian(q):
    eps = 1e-7
    p0, r0 = _planar(q[None])
    jp, jr = np.zeros((3, 3)), np.zeros((3, 3))
    for d in range(3):
        dq = q.copy()
        dq[d] += eps
        p1, r1 = _planar(dq[None])
        jp[:, d] = (p1[0] - p0[0]) / eps
        jr[:, d] = pin.log3(r0[0].T @ r1[0]) / eps
    return jp, jr


def _term():
    target_p, target_r = _planar(np.array([[0.3, 0.4, -0.2]]))
    return Landmark(
        weight=2.0, at=np.array([5]), positions=target_p, rotations=target_r,
        rotation_weight=0.5, pose=_planar, jacobian=_planar_jacobian,
    )  # fmt: skip


def test_the_gauss_newton_residuals_are_the_term_and_their_jacobian_is_its_derivative():
    term = _term()
    q = np.array([[0.1], [0.5], [0.3]])  # (D, V)
    r, jac = term.gauss_newton(q)
    assert float(r @ r) == pytest.approx(float(term._per_via(q).sum()), rel=1e-12)
    eps = 1e-6
    for d in range(3):
        dq = q.copy()
        dq[d, 0] += eps
        numeric = (term.gauss_newton(dq)[0] - r) / eps
        np.testing.assert_allclose(jac[:, d, 0], numeric, atol=1e-4)


def test_a_landmark_met_costs_nothing_and_a_position_only_one_ignores_the_rotation():
    term = _term()
    q = np.array([[0.3], [0.4], [-0.2]])
    assert term._per_via(q)[0] == pytest.approx(0.0, abs=1e-20)
    position_only = Landmark(
        weight=2.0, at=term.at, positions=term.positions,
        rotations=np.full((1, 3, 3), np.nan), pose=_planar, jacobian=_planar_jacobian,
    )  # fmt: skip
    # the same position reached with another last angle: no cost without an orientation
    q2 = np.array([[0.3], [0.4], [-0.2]])
    p, _ = _planar(q2[:, 0][None])
    assert position_only._per_via(q2)[0] == pytest.approx(0.0, abs=1e-20)
    moved = q2 + np.array([[0.0], [0.0], [0.1]])
    p_moved, _ = _planar(moved[:, 0][None])
    expected = 2.0 * float(((p_moved - p) ** 2).sum())
    assert position_only._per_via(moved)[0] == pytest.approx(expected, rel=1e-12)
    assert term._per_via(moved)[0] == pytest.approx(expected + 0.5 * 0.1**2, rel=1e-9)
