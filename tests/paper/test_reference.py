"""The minimum-acceleration reference: a hand case, exactness, optimality, the planner's grid."""

import numpy as np
import pytest

from alts_pin import load_robot, paper_task
from alts_pin.core.config import Config
from alts_pin.paper import reference as ref
from alts_pin.planner import make_dmp, plan


def test_hand_case_without_via():
    # N = 4, dt = 1, 0 -> 1 at rest: minimise q1² + (q2−2q1)² + (1−2q2+q1)² + (q2−1)²
    # by hand: q1 = 0.3, q2 = 0.7; accelerations 0.3, 0.1, −0.1, −0.3
    r = ref.min_acceleration(np.zeros(1), np.ones(1), (), np.zeros((0, 1)), 4, 1.0)
    np.testing.assert_allclose(r.q[:, 0], [0.0, 0.3, 0.7, 1.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(r.qdd[:4, 0], [0.3, 0.1, -0.1, -0.3], atol=1e-12)
    assert r.terms["acceleration"] == pytest.approx(0.5 * 1e3 * 0.2, rel=1e-12)
    assert r.terms["via"] == 0.0 and r.terms["terminal"] == pytest.approx(0.0, abs=1e-20)


def test_hand_case_with_via():
    # the same with q2 = 0.5: minimise q1² + (0.5−2q1)² + q1² + 0.25 → q1 = 1/6
    r = ref.min_acceleration(np.zeros(1), np.ones(1), (2,), np.array([[0.5]]), 4, 1.0)
    np.testing.assert_allclose(r.q[:, 0], [0.0, 1 / 6, 0.5, 1.0, 1.0], atol=1e-12)
    expected = 0.5 * 1e3 * ((1 / 6) ** 2 + (0.5 - 1 / 3) ** 2 + (1 / 6) ** 2 + 0.25)
    assert r.cost == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize(
    ("robot", "two_via"), [("scara", False), ("scara", True), ("planar10", True), ("ur5", False)]
)
def test_meets_vias_and_goal_exactly_at_rest_and_is_optimal(robot, two_via):
    task = paper_task(robot, via=None if two_via else (1.3,), two_via=two_via)
    r = ref.for_task(task)
    np.testing.assert_array_equal(r.q[0], task.start)
    for v, m in zip(task.vias, task.via_steps, strict=True):
        np.testing.assert_array_equal(r.q[m], v.q)
    np.testing.assert_array_equal(r.q[-1], task.goal)
    assert np.abs(r.qd[-1]).max() == 0.0 and r.qd[0].max() == 0.0
    assert r.terms["via"] == 0.0 and r.terms["terminal"] == 0.0
    # first-order optimality: the gradient in every free position vanishes
    a = ref.second_differences(task.n_steps, task.dt) * task.dt**2
    fixed = {0, task.n_steps - 1, task.n_steps, *task.via_steps}
    free = [i for i in range(task.n_steps + 1) if i not in fixed]
    grad = a[:, free].T @ (a @ r.q)
    assert np.abs(grad).max() < 1e-9 * np.abs(r.q).max()
    # any admissible perturbation costs more
    rng = np.random.default_rng(0)
    q = r.q.copy()
    q[free] += 1e-3 * rng.standard_normal((len(free), task.n_joints))
    vq = np.array([v.q for v in task.vias])
    worse = ref.trajectory_terms(q, task.dt, task.goal, task.via_steps, vq)
    assert worse["acceleration"] > r.terms["acceleration"]
    # the soft optimum of the same three terms is a lower bound
    assert ref.soft_for_task(task).cost <= r.cost


def test_same_discretisation_as_the_planner_and_below_every_planner():
    task = paper_task(load_robot("scara"), via=(1.5,))
    r = ref.for_task(task)
    vq = np.array([v.q for v in task.vias])
    for method in ("lwr-pi2", "ilwr-pi2"):
        res = plan(task, method, seed=0, updates=150, profile="eq31")
        # eq. (31)'s trajectory terms recomputed from q alone equal the planner's own
        terms = ref.trajectory_terms(res.q, task.dt, task.goal, task.via_steps, vq)
        for k, v in terms.items():
            assert v == pytest.approx(res.cost.terms[k], rel=1e-9, abs=1e-9)
        planner = sum(res.cost.terms[k] for k in ref.TRAJECTORY_TERMS)
        assert r.cost < planner
        assert ref.soft_for_task(task).cost < planner
        # with the forcing term: a bound on eq. (31) without its basis term, for any DMP
        dmp = make_dmp("ilwr", task, Config.from_options("eq31"))
        bound = ref.soft_for_task(task, forcing=dmp)
        assert bound.cost < res.cost.total - res.cost.terms["basis"]
        # its forcing is the planner's forcing when evaluated on the planner's trajectory
        qd, qdd = ref.derivatives(res.q, task.dt)
        f = dmp.tau_x**2 * qdd - dmp.alpha_x * (dmp.beta_x * (task.goal - res.q) - dmp.tau_x * qd)
        assert 0.5 * (f[:-1] ** 2).sum() == pytest.approx(res.cost.terms["forcing"], rel=1e-6)


def test_rejects_a_via_on_the_fixed_end():
    with pytest.raises(ValueError, match="via steps"):
        ref.min_acceleration(np.zeros(1), np.ones(1), (4,), np.zeros((1, 1)), 5, 1.0)
