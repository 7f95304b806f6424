"""A cost is a sum of terms: eq. (31) term by term against a hand computation, every term's
pricing (per step, per joint) against its own least-squares residuals, constraints unpriced."""

import numpy as np
import pytest

from alts_pin.core.cost import Cost, eq31, of_weights, per_step, totals
from alts_pin.core.problem import Layout, Signals, Targets
from alts_pin.core.terms import TERMS, Acceleration, Jerk, Terminal, Via


def _full(q, qd, qdd, f, rows_sq, dt=0.01):
    return Signals(
        q.shape[-1] - 1, dt, trajectories={"q": q, "qd": qd, "qdd": qdd, "f": f}, rows_sq=rows_sq
    )


def test_every_term_of_eq31_against_a_hand_computation():
    # one joint, N = 3 control steps, a via at state 2
    q = np.array([[0.0, 0.1, 0.3, 0.45]])
    qd = np.array([[0.0, 1.0, 2.0, 1.5]])
    qdd = np.array([[10.0, 10.0, -5.0, 2.0]])
    f = np.array([[3.0, -2.0, 1.0, 9.0]])
    rows_sq = np.array([[0.5, 0.25, 1.0, 7.0]])
    tg = Targets(goal=np.array([0.5]), via_index=np.array([2]), via_q=np.array([[0.29]]))
    terms = eq31().step_costs(_full(q, qd, qdd, f, rows_sq), tg)
    tot = {k: float(v) for k, v in totals(terms).items()}
    assert list(tot) == ["acceleration", "forcing", "via", "terminal", "basis"]
    assert np.isclose(tot["acceleration"], 0.5 * 1e3 * (100 + 100 + 25))
    assert np.isclose(tot["forcing"], 0.5 * (9 + 4 + 1))
    assert np.isclose(tot["via"], 1e10 * 0.01**2)
    assert np.isclose(tot["terminal"], 1e3 * (1.5**2 + 0.05**2))
    assert np.isclose(tot["basis"], 0.1 * (0.5 + 0.25 + 1.0))
    # state costs sit on the control step that produced the state
    assert terms["via"][0, 1] > 0 and terms["via"][0, [0, 2]].sum() == 0
    assert terms["terminal"][0, 2] > 0
    np.testing.assert_allclose(per_step(terms).sum(), sum(tot.values()))


def test_costs_are_batched_over_rollouts_and_summed_over_several_vias():
    rng = np.random.default_rng(0)
    q, qd, qdd, f = (rng.normal(size=(5, 2, 11)) for _ in range(4))
    tg = Targets(np.zeros(2), np.array([3, 7]), rng.normal(size=(2, 2)))
    terms = eq31().step_costs(_full(q, qd, qdd, f, np.ones((2, 11))), tg)
    via = totals(terms)["via"]
    want = 1e10 * ((q[:, :, 3] - tg.via_q[0]) ** 2 + (q[:, :, 7] - tg.via_q[1]) ** 2).sum(-1)
    np.testing.assert_allclose(via, want)
    assert per_step(terms).shape == (5, 10)


def _priced_signals(cost, tg, q, qd, qdd, phi, gain, rows_sq, dt):
    """The learner's form of the same rollouts: their columns of the cost's layout."""
    n = q.shape[-1] - 1
    layout = Layout.of(cost.needs(n, tg))
    basis = cost.weight("basis") * rows_sq[:, :n]
    return Signals(
        n, dt, x=layout.pick(q, qd, qdd), layout=layout, phi=phi[..., :n],
        half_gain2=0.5 * cost.weight("forcing") * gain[:, :n] ** 2,
        basis_step=basis.sum(0), basis_joint=basis.sum(1),
    )  # fmt: skip


@pytest.mark.parametrize(
    "cost",
    [
        eq31(),
        of_weights({"acceleration": 7.0, "jerk": 3e-2, "forcing": 0.2, "via": 50.0}),
        Cost((Acceleration(2.0), Jerk(1.0), Via(1.0, exact=True), Terminal(4.0))),
    ],
    ids=["eq31", "weighted", "with-a-constraint"],
)
def test_the_learners_pricing_is_the_full_rollouts_and_the_residuals(cost):
    rng = np.random.default_rng(1)
    k, d, n, dt = 4, 3, 12, 0.05
    q, qd, qdd = (rng.normal(size=(k, d, n + 1)) for _ in range(3))
    phi, gain = rng.normal(size=(k, d, n + 1)), rng.uniform(0.5, 2, (d, n + 1))
    rows_sq = rng.uniform(0, 1, (d, n + 1))
    tg = Targets(rng.normal(size=d), np.array([4, 9]), rng.normal(size=(2, d)))
    full = cost.step_costs(_full(q, qd, qdd, phi * gain, rows_sq, dt), tg)
    priced = _priced_signals(cost, tg, q, qd, qdd, phi, gain, rows_sq, dt)
    steps = cost.price_steps(priced, tg, k)
    joints = cost.price_joints(priced, tg, k, d)
    np.testing.assert_allclose(steps, per_step(full), rtol=1e-12)
    np.testing.assert_allclose(joints, sum(v.sum(-1) for v in full.values()), rtol=1e-12)
    assert set(full) == {t.name for t in cost.priced}  # a constraint is never priced
    # a quadratic term is the sum of squares of its residuals (the exact solver's rows)
    signals = {"q": q, "qd": qd, "qdd": qdd, "f": phi * gain}
    prev = np.concatenate([np.zeros_like(qdd[..., :1]), qdd[..., :-1]], -1)
    signals["jerk"] = (qdd - prev) / dt
    for t in cost.priced:
        if t.quadratic:
            got = sum(
                ((r.scale * (signals[r.signal][..., r.steps] - _target(r))) ** 2).sum()
                for nm, r in cost.residuals(n, tg)
                if nm == t.name
            )
            assert got == pytest.approx(totals(full)[t.name].sum(), rel=1e-12)


def _target(r):
    return 0.0 if r.target is None else np.asarray(r.target).T


def test_a_zero_weight_switches_its_term_off_and_names_are_the_options():
    cost = of_weights({"acceleration": 1.0, "forcing": 0.0, "via": 2.0}, exact={"terminal"})
    assert [t.name for t in cost.terms] == ["acceleration", "via", "terminal"]
    assert [t.name for t in cost.constraints] == ["terminal"]
    assert cost.weight("forcing") == 0.0 and cost.separable and cost.quadratic
    assert set(TERMS) == {"acceleration", "jerk", "forcing", "via", "terminal", "basis", "limits"}
    with pytest.raises(ValueError, match="once"):
        Cost((Acceleration(1.0), Acceleration(2.0)))
