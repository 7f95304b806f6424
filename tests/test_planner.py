"""The planner on the paper's tasks: what issue 3's acceptance asks, measured."""

import json

import numpy as np
import pytest

from alts_pin import load_robot, paper_task
from alts_pin.errors import ConfigError, TaskError
from alts_pin.planner import METHODS, plan
from alts_pin.result import Result


@pytest.fixture(scope="module")
def scara():
    return load_robot("scara")


def _via_errors(res, task):
    return [np.abs(res.q[m] - v.q) for v, m in zip(task.vias, task.via_steps, strict=True)]


def test_scara_one_via_alts_passes_the_via_and_reaches_the_goal(scara):
    task = paper_task(scara, via=(1.5,))
    res = plan(task, "alts", seed=0)
    (err,) = _via_errors(res, task)
    assert err.max() <= 1e-3, err
    assert np.abs(res.q[-1] - task.goal).max() <= 1e-3
    assert np.abs(res.qd[-1]).max() <= 1e-2
    assert res.cost.total < res.cost.initial
    np.testing.assert_array_equal(res.q[0], task.start)


def test_scara_two_vias_alts_passes_both(scara):
    task = paper_task(scara, two_via=True)
    res = plan(task, "alts", seed=0)
    for err in _via_errors(res, task):
        assert err.max() <= 5e-3, err
    assert np.abs(res.q[-1] - task.goal).max() <= 1e-3


def test_ur5_passes_the_landmark_within_a_millimetre():
    task = paper_task(load_robot("ur5"), via=(1.5,))
    res = plan(task, "alts", seed=0)
    m = task.via_steps[0]
    assert np.linalg.norm(res.ee_path[m] - task.vias[0].position) <= 1e-3
    assert res.errors.vias[0].cartesian_mm <= 1.0
    assert np.abs(res.q[-1] - task.goal).max() <= 1e-3 and res.errors.goal_mm < 1.0
    # the end-effector path is Pinocchio's FK of the planned q
    np.testing.assert_allclose(res.ee_path[m], task.robot.position(task.full_q(res.q[m])))


def test_same_seed_gives_bitwise_the_same_result(scara):
    task = paper_task(scara, via=(1.25,))
    a, b = plan(task, "alts", seed=7, updates=80), plan(task, "alts", seed=7, updates=80)
    c = plan(task, "alts", seed=8, updates=80)
    da, db = a.to_dict(), b.to_dict()
    for d in (da, db):
        d.pop("timing")
        d["optimality"].pop("seconds")
    assert da == db
    assert not np.array_equal(a.q, c.q)


def test_result_json_round_trip_and_fields(scara, tmp_path):
    task = paper_task(scara, via=(1.5,))
    res = plan(task, "ilwr-pi2", seed=1, updates=30)
    path = res.to_json(tmp_path / "sub" / "out.json")
    raw = json.loads(path.read_text())
    need = {
        "robot",
        "frame",
        "joint_names",
        "method",
        "seed",
        "config",
        "dt",
        "duration",
        "t",
        "q",
        "qd",
        "qdd",
        "start",
        "goal",
        "vias",
        "ee_path",
        "cost",
        "history",
        "basis",
        "timing",
        "versions",
    }
    assert need <= set(raw)
    assert len(raw["t"]) == 501 and np.shape(raw["q"]) == (501, 3)
    assert np.shape(raw["ee_path"]) == (501, 3)
    assert set(raw["cost"]) >= {"total", "terms"} and len(raw["history"]) == 30
    assert raw["vias"][0]["position"] is not None
    assert not list(tmp_path.glob("sub/.out.json.*"))  # no temporary file left behind
    back = Result.from_json(path)
    np.testing.assert_array_equal(back.q, res.q)
    assert back.cost == res.cost and back.config == res.config


def test_every_method_runs_and_the_q_grid_is_semi_implicit_euler(scara):
    task = paper_task(scara, via=(1.5,))
    for method in METHODS:
        res = plan(task, method, seed=0, updates=20)
        np.testing.assert_allclose(np.diff(res.q, axis=0), res.dt * res.qd[1:], atol=1e-12)
        np.testing.assert_allclose(np.diff(res.qd, axis=0), res.dt * res.qdd[:-1], atol=1e-9)


def test_a_users_demonstration_is_imitated(scara, tmp_path):
    task = paper_task(scara, via=(1.5,))
    t = np.linspace(0, 5, 101)
    u = np.clip(t / 3.5, 0, 1)
    q = np.outer(3 * u**2 - 2 * u**3, task.goal)  # a cubic that is done by 3.5 s
    csv = tmp_path / "demo.csv"
    np.savetxt(csv, np.column_stack([t, q]), delimiter=",", header="t,q1,q2,q3", comments="")
    from alts_pin.demo import read_csv

    res = plan(task, "ilwr-pi2", seed=0, updates=1, demo=read_csv(csv), profile="eq31")
    np.testing.assert_allclose(res.demo[::5], q, atol=1e-9)
    assert np.abs(res.q_initial - res.demo).max() < 0.05  # the LfD policy follows the demo
    # the default's policies meet the via and end at rest: the LfD policy is put there
    res = plan(task, "ilwr-pi2", seed=0, updates=1, demo=read_csv(csv))
    assert np.abs(res.q_initial[150] - task.vias[0].q).max() < 1e-9
    assert np.abs(res.q_initial[-2:] - task.goal).max() < 1e-9
    with pytest.raises(TaskError, match="3 joint columns"):
        plan(task, "alts", demo=(t, q[:, :2]))


def test_bad_options_are_errors(scara):
    task = paper_task(scara, via=(1.5,))
    with pytest.raises(ConfigError, match="unknown method 'alt'"):
        plan(task, "alt")
    with pytest.raises(ConfigError, match="did you mean 'updates'"):
        plan(task, "alts", update=3)


def test_scara_ilwr_pi2_beats_lwr_pi2_over_via_times(scara):
    """Table I's first ordering, reduced: 2 via times × 2 seeds (docs/algorithm.md §10 runs 4 × 5).

    ALTS is not asserted below iLWR-PI²: in our implementation it is not (docs/algorithm.md §10).
    """
    mean = {}
    for method in ("lwr-pi2", "ilwr-pi2"):
        costs = [
            plan(paper_task(scara, via=(tv,)), method, seed=s, profile="eq31").cost.total
            for tv in (1.25, 1.95)
            for s in (0, 1)
        ]
        mean[method] = np.mean(costs)
    assert mean["ilwr-pi2"] < 0.8 * mean["lwr-pi2"], mean


def test_a_joint_that_cannot_reach_its_via_is_reported_and_goal_scaling_off_fixes_it(scara):
    from alts_pin import make_task

    task = make_task(
        scara, [0.0, 0.0, 0.0], [0.5, 0.5, 0.0], [(1.5, [0.1, 0.2, 0.3])], joints=("q1", "q2", "q3")
    )
    res = plan(task, "ilwr-pi2", seed=0, profile="eq31")
    assert len(res.warnings) == 2 and "q3" in res.warnings[0] and not res.ok
    assert "goal_scaling=False" in res.warnings[0]
    assert res.warnings[1].startswith("via at 1.5 s missed by 3.00e-01 rad")
    assert abs(res.q[150, 2]) < 1e-12  # no forcing at all on q3: it stays put
    fixed = plan(task, "ilwr-pi2", seed=0, profile="eq31", goal_scaling=False)
    assert fixed.warnings == [] and fixed.ok
    assert np.abs(fixed.q[150] - [0.1, 0.2, 0.3]).max() < 2e-3
    assert np.abs(fixed.q[-1] - task.goal).max() < 1e-3


@pytest.mark.parametrize("robot", ["scara", "planar10", "ur5"])
def test_every_result_carries_a_certificate_below_its_cost(robot):
    task = paper_task(robot, via=(1.5,))
    for name, method in METHODS.items():
        res = plan(task, name, seed=0, updates=30)
        o = res.optimality
        assert o is not None, name
        # an exact method's cost is its optimum up to rounding; no method goes below it
        assert o.optimum <= res.cost.total * (1 + 1e-9), name
        assert o.bound <= o.optimum, name
        assert res.timing["certificate_s"] == o.seconds
        if method.solver == "exact":
            assert res.rollouts == 0 and res.history == [], name
            assert abs(o.optimizer_gap) <= 1e-9, name
        else:
            assert o.optimizer_gap > 0, name


def test_ilwr_exact_on_scara_is_its_optimum_and_passes_the_via(scara):
    res = plan(paper_task(scara, via=(1.5,)), "ilwr-exact", seed=0, profile="eq31")
    o = res.optimality
    assert res.cost.total == pytest.approx(o.optimum, rel=1e-9)
    assert 0 < o.basis_gap <= 5e-3
    # eq. (31)'s own optimum stops 1.1e-4 rad short of the via (its weight 1e10 against the
    # acceleration's); the any-trajectory bound's trajectory misses it by as much
    assert o.via_error <= 2e-4
    assert res.errors.vias[0].joint_rad == pytest.approx(o.via_error, rel=1e-6)
    assert np.abs(res.q[-1] - res.goal).max() <= 1e-3
    assert res.cost.initial > res.cost.total  # the LfD policy is the starting point reported


def test_alts_exact_is_never_above_ilwr_exact(scara, tmp_path):
    gaps = {}
    for two_via in (False, True):
        task = paper_task(scara, via=None if two_via else (1.5,), two_via=two_via)
        for basis in (4, 10):
            a = plan(task, "alts-exact", seed=0, basis=basis)
            i = plan(task, "ilwr-exact", seed=0, basis=basis)
            assert a.optimality.optimum <= i.optimality.optimum * (1 + 1e-12), (two_via, basis)
            assert a.cost.total == pytest.approx(a.optimality.optimum, rel=1e-9)
            assert a.bases, "the proposals are recorded"
            back = Result.from_json(a.to_json(tmp_path / "a.json"))
            assert [b.kept for b in back.bases] == [b.kept for b in a.bases]
            assert back.optimality == a.optimality
            gaps[two_via, basis] = (i.optimality.basis_gap, a.optimality.basis_gap)
    # Γ = 4 on two vias: the searched basis is several times closer to any DMP's optimum
    uniform, searched = gaps[True, 4]
    assert uniform > 0.03 and searched < 0.3 * uniform, gaps
