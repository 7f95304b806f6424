import numpy as np

from alts_pin.core.cost import TERMS, CostWeights, Targets, per_step, step_costs, totals


def test_every_term_of_eq31_against_a_hand_computation():
    # one joint, N = 3 control steps, a via at state 2
    q = np.array([[0.0, 0.1, 0.3, 0.45]])
    qd = np.array([[0.0, 1.0, 2.0, 1.5]])
    qdd = np.array([[10.0, 10.0, -5.0, 2.0]])
    f = np.array([[3.0, -2.0, 1.0, 9.0]])
    rows_sq = np.array([[0.5, 0.25, 1.0, 7.0]])
    tg = Targets(goal=np.array([0.5]), via_index=np.array([2]), via_q=np.array([[0.29]]))
    w = CostWeights()
    terms = step_costs(q, qd, qdd, f, rows_sq, tg, w)
    tot = {k: float(v) for k, v in totals(terms).items()}
    assert set(tot) == set(TERMS)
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
    terms = step_costs(q, qd, qdd, f, np.ones((2, 11)), tg)
    via = totals(terms)["via"]
    want = 1e10 * ((q[:, :, 3] - tg.via_q[0]) ** 2 + (q[:, :, 7] - tg.via_q[1]) ** 2).sum(-1)
    np.testing.assert_allclose(via, want)
    assert per_step(terms).shape == (5, 10)
