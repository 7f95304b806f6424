"""Property tests (hypothesis): kinematic round trips, result files, plans on random tasks."""

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import alts_pin as ap

SETTINGS = settings(
    max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
ROBOTS = {name: ap.load_robot(name) for name in ("scara", "planar10", "ur5")}


def _inside(robot: ap.Robot, u: np.ndarray, margin: float = 0.05) -> np.ndarray:
    """A configuration from u ∈ [0, 1]^nq, inside the limits (finite box for unbounded ones)."""
    lo = np.maximum(robot.lower, -np.pi)
    hi = np.minimum(robot.upper, np.pi)
    return lo + (hi - lo) * (margin + (1 - 2 * margin) * u)


def _units(n: int):
    return st.lists(st.floats(0, 1), min_size=n, max_size=n).map(np.array)


@pytest.mark.parametrize("name", list(ROBOTS))
@SETTINGS
@given(data=st.data())
def test_ik_reaches_the_forward_kinematics_of_any_configuration(name, data):
    robot = ROBOTS[name]
    q = _inside(robot, data.draw(_units(robot.nq)))
    target = robot.position(q)
    found = robot.ik(target, rng=np.random.default_rng(0))
    assert np.linalg.norm(robot.position(found) - target) <= 1e-6
    assert np.all(found >= robot.lower - 1e-9) and np.all(found <= robot.upper + 1e-9)


@SETTINGS
@given(
    start=_units(3),
    goal=_units(3),
    via=_units(3),
    t_via=st.integers(30, 470).map(lambda k: k / 100),
    method=st.sampled_from(sorted(ap.METHODS)),
)
def test_every_method_plans_a_finite_trajectory_from_the_start(start, goal, via, t_via, method):
    robot = ROBOTS["scara"]
    joints = ("q1", "q2", "q3")
    idx = robot.joint_indices(joints)
    pts = [_inside(robot, np.r_[u, 0.5])[idx] for u in (start, goal, via)]
    task = ap.make_task(robot, pts[0], pts[1], [(t_via, pts[2])], joints=joints, cartesian=False)
    # any points at any via time: many admit no plan within the limits (tests/test_plan_limits.py
    # says so); what is tested here is the integration, so the limits are only checked
    res = ap.plan(task, method, seed=0, updates=6, rollouts=6, reuse=3, elites=3, limits="check")
    assert np.isfinite(res.q).all() and np.isfinite(res.qd).all() and np.isfinite(res.qdd).all()
    np.testing.assert_array_equal(res.q[0], task.start)
    assert np.isfinite(res.cost.total) and res.cost.total > 0


@SETTINGS
@given(
    n=st.integers(2, 40),
    d=st.integers(1, 4),
    seed=st.integers(0, 2**32 - 1),
    warnings=st.lists(st.text(max_size=30), max_size=3),
)
def test_a_result_survives_its_json_file(n, d, seed, warnings):
    rng = np.random.default_rng(seed)
    res = ap.plan(ap.paper_task("scara", via=1.5), "ilwr-pi2", seed=0, updates=2)
    # a result of another shape: every array drawn anew, lengths consistent
    arrays = {k: rng.normal(size=(n, d)) for k in ("q", "qd", "qdd", "demo", "q_initial")}
    d_ = res.to_dict()
    d_.update({k: v.tolist() for k, v in arrays.items()})
    d_.update(
        t=np.arange(n).tolist(),
        joint_names=[f"j{k}" for k in range(d)],
        start=rng.normal(size=d).tolist(),
        goal=rng.normal(size=d).tolist(),
        ee_path=rng.normal(size=(n, 3)).tolist(),
        vias=[
            {
                "t": 0.5,
                "q": rng.normal(size=d).tolist(),
                "position": None,
                "rotation": None,
                "space": "joint",
            }
        ],
        basis={"centers": rng.random((d, 3)).tolist(), "widths": rng.random((d, 3)).tolist()},
        bases=[],
        warnings=warnings,
    )
    back = ap.Result.from_dict(json.loads(json.dumps(d_)))
    assert back.to_dict() == d_
    np.testing.assert_array_equal(back.q, arrays["q"])


@SETTINGS
@given(
    seed=st.integers(0, 2**32 - 1),
    n_kernels=st.integers(3, 12),
    spread=st.floats(5.0, 120.0),
    kind=st.sampled_from(["ilwr", "lwr"]),
)
def test_lfd_then_a_rollout_reproduces_random_smooth_demonstrations(seed, n_kernels, spread, kind):
    from alts_pin.core import alts
    from alts_pin.core.basis import Basis
    from alts_pin.core.dmp import DMP, demo_derivatives, fit_weights, target_forcing
    from alts_pin.core.learner import Space, policy_phi
    from alts_pin.core.problem import Problem, Targets

    rng = np.random.default_rng(seed)
    dmp = DMP(kind, 5.0, 0.01, tau=5.0, tau_x=1.25)
    x0, g = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
    basis = dmp.initial_basis(3, n_kernels)
    if kind == "ilwr":  # kernels anywhere, as after basis learning
        c = np.sort(rng.uniform(0, 1, (3, n_kernels)), axis=1)
        basis = Basis(c, rng.uniform(0.5, 2.0, (3, n_kernels)) / n_kernels)
    problem = Problem(x0, Targets(g, np.zeros(0, int), np.zeros((0, 3))), g - x0)
    space = Space.of(dmp, basis, False)
    w_true = rng.normal(0, spread, (3, space.rows.shape[-1]))
    demo = alts.evaluate(dmp, space, problem, policy_phi(space, w_true)).q[0]
    v, a = demo_derivatives(demo, dmp.dt)
    w = fit_weights(space.rows, target_forcing(dmp, demo, v, a, g), problem.scale, 1e-12)
    q = alts.evaluate(dmp, space, problem, policy_phi(space, w)).q[0]
    assert np.abs(q - demo).max() <= 1e-6 * (1 + np.abs(demo).max())
