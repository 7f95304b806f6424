"""The clearance term on batched distance functions (no robot): its value per step, the learner's
and the full rollouts' views agree, and its Gauss–Newton rows are the term's residuals with the
derivative of the distances."""

import numpy as np
import pytest

from alts_pin.core.clearance import Clearance

CENTRE = np.array([0.3, -0.2])


def _distances(q):  # (B, 2) -> (B, 2): a point q against a ball and the plane q0 = 0
    return np.stack([np.linalg.norm(q - CENTRE, axis=-1) - 0.1, q[:, 0]], axis=-1)


def _evaluate(q):
    diff = q - CENTRE
    ball = diff / np.linalg.norm(diff, axis=-1, keepdims=True)
    plane = np.broadcast_to([1.0, 0.0], q.shape)
    return _distances(q), np.stack([ball, plane], axis=1)  # (B, 2), (B, 2, 2)


TERM = Clearance(1e4, at=np.array([2, 5, 8]), margin=0.05, distances=_distances, evaluate=_evaluate)


def test_the_penalty_below_the_margin_per_step():
    q = np.array([[0.32, 0.3, 0.9], [-0.2, 0.0, 0.0]])  # (D, S): near the ball, then far
    per = TERM._per_via(q)
    d = _distances(q.T)
    expected = 1e4 * (np.maximum(0.05 - d, 0.0) ** 2).sum(-1)
    np.testing.assert_allclose(per, expected)
    assert per[0] > 0 and per[2] == 0.0  # inside the ball's margin; clear of both


def test_learner_and_full_rollout_views_agree():
    rng = np.random.default_rng(0)
    q = 0.3 + 0.2 * rng.normal(size=(4, 2, 10))  # K rollouts, D joints, N + 1 steps
    sig = type("S", (), {"full": lambda self, name: q, "get": lambda self, name, at: q[..., at]})()
    sig.n = 9
    steps = TERM.steps(sig, None)
    rows = TERM.step_costs(sig, 9, None)
    assert steps.shape == (4, 9) and rows.shape == (4, 1, 9)
    np.testing.assert_allclose(rows[:, 0], steps)
    np.testing.assert_allclose(steps[:, [1, 4, 7]], TERM._per_via(q[..., [2, 5, 8]]))
    assert not steps[:, [0, 2, 3, 5, 6, 8]].any()  # each checked step charged to the one before


def test_gauss_newton_rows_are_the_residuals_and_their_derivative():
    q = np.array([[0.31, 0.02, 0.9], [-0.25, 0.4, 0.0]])
    r, jac = TERM.gauss_newton(q)
    assert float(r @ r) == pytest.approx(TERM._per_via(q).sum())
    assert len(r) == 2  # the ball at step 0, the plane at step 1; step 2 clear of both
    h = 1e-7
    for d in range(2):
        for s in range(3):
            dq = np.zeros_like(q)
            dq[d, s] = h
            num = (TERM.gauss_newton(q + dq)[0] - TERM.gauss_newton(q - dq)[0]) / (2 * h)
            np.testing.assert_allclose(jac[:, d, s], num, atol=1e-5)
    clear = TERM.gauss_newton(np.array([[0.9, 0.9, 0.9], [0.5, 0.5, 0.5]]))
    assert clear[0].tolist() == [0.0] and not clear[1].any()
