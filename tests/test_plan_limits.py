"""Plans within the robot's limits by construction (issue 19, items 1 and 2): the exact methods
solve under the limits, the learners price them, a task whose times admit no plan within them
names the time scale that works, and --time-scale stretches a task's times.

The plans are checked independently of the planner: from the exported CSV's positions alone,
by finite differences, against the limits read from the URDF's XML."""

import csv
import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import alts_pin as ap
from alts_pin.cli import main
from alts_pin.core.limited import within_limits
from alts_pin.core.optimum import optimum
from alts_pin.limits import plan_bounds
from alts_pin.problems import make_dmp, problem_of
from alts_pin.retime import retimed, smallest_scale, stretched


def _run(capfd, *argv):
    code = main(list(argv))
    cap = capfd.readouterr()
    return code, cap.out, cap.err


def _urdf_limits(path) -> dict[str, tuple[float, float, float]]:
    """(lower, upper, velocity) of every joint with a <limit>, read from the XML itself."""
    out = {}
    for joint in ET.parse(path).getroot().iter("joint"):
        lim = joint.find("limit")
        if lim is not None and joint.get("type") != "fixed":
            out[joint.get("name")] = tuple(
                float(lim.get(k, "nan")) for k in ("lower", "upper", "velocity")
            )
    return out


def _csv_plan(path) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """t and each joint's positions of an exported CSV (the columns without a suffix)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    head, body = rows[0], np.array(rows[1:], dtype=float)
    t = body[:, head.index("t")]
    return t, {h: body[:, k] for k, h in enumerate(head) if h != "t" and "." not in h}


def _within_urdf(csv_path, urdf_path, slack=1e-9):
    """Every joint of the CSV within the URDF's position range and velocity limit, by finite
    differences of the positions; returns the largest velocity share."""
    t, q = _csv_plan(csv_path)
    dt = t[1] - t[0]
    limits = _urdf_limits(urdf_path)
    worst = 0.0
    for name, x in q.items():
        lower, upper, velocity = limits[name]
        assert lower - slack <= x.min() and x.max() <= upper + slack, name
        share = np.abs(np.diff(x) / dt).max() / velocity
        assert share <= 1 + slack, (name, share)
        worst = max(worst, share)
    return worst, t, q


@pytest.fixture(scope="module")
def ur5_urdf():
    return ap.load_robot("ur5").urdf_path


@pytest.mark.parametrize("method", ["ilwr-exact", None])  # None: the default method (alts)
def test_ur5_via_at_0_45_s_plans_within_every_limit_through_the_via(
    method, tmp_path, capfd, ur5_urdf
):
    out = tmp_path / "p.csv"
    argv = ["plan", "--urdf", "ur5", "--via", "0.45", "--csv", str(out), "--strict"]
    code, stdout, err = _run(capfd, *argv, *(["--method", method] if method else []))
    assert code == 0 and "warning" not in err, err
    worst, t, q = _within_urdf(out, ur5_urdf)
    # the limit binds: without it shoulder_lift runs 1.27x over (tests/test_limits.py)
    assert worst > 0.97
    via = ap.paper_task("ur5", via=0.45).vias[0]
    at = int(np.argmin(np.abs(t - 0.45)))
    got = np.array([q[j][at] for j in ap.paper_task("ur5", via=0.45).joints])
    assert np.abs(got - via.q).max() < 1e-6
    if method == "ilwr-exact":
        assert "the optimum of its basis under the robot's limits" in stdout


def test_ur5_via_at_0_3_s_has_no_plan_within_limits_and_auto_finds_the_time_scale(
    tmp_path, capfd, ur5_urdf
):
    argv = ["plan", "--urdf", "ur5", "--via", "0.3", "--method", "ilwr-exact"]
    code, _, err = _run(capfd, *argv)
    lines = err.strip().splitlines()
    assert code == 1 and len(lines) == 1 and lines[0].startswith("alts-pin: error: "), err
    assert "shoulder_lift_joint" in lines[0] and "--limits check" in lines[0]
    scale = float(re.search(r"smallest time scale that works is ([\d.]+)", lines[0]).group(1))
    assert 1.2 < scale < 2.0
    first = float(re.search(r"the first via at ([\d.]+) s", lines[0]).group(1))
    assert 0.377 < first < 0.6  # shoulder_lift needs 0.377 s at its limit alone
    out = tmp_path / "p.csv"
    code, stdout, err = _run(capfd, *argv, "--time-scale", "auto", "--csv", str(out), "--strict")
    assert code == 0 and "warning" not in err, err
    assert f"time scale {scale:.4g} (the smallest" in stdout
    _within_urdf(out, ur5_urdf)
    t, _ = _csv_plan(out)
    assert t[-1] == pytest.approx(round(5 * scale, 2))
    # a scale just below it has none: the one found is the smallest (to the grid)
    code, _, err = _run(capfd, *argv, "--time-scale", f"{scale - 0.02:.3f}")
    assert code == 1 and "no plan within the robot's limits" in err


def test_the_api_raises_limits_error_with_the_scale_and_check_is_todays_behaviour():
    task = ap.paper_task("ur5", via=0.3)
    with pytest.raises(ap.LimitsError, match="smallest time scale") as info:
        ap.plan(task, "ilwr-exact")
    assert info.value.scale == pytest.approx(smallest_scale(task, "ilwr-exact"))
    checked = ap.plan(task, "ilwr-exact", limits="check")
    assert not checked.ok and checked.optimality.kind == "optimum"
    lift = next(j for j in checked.limits.joints if j.joint == "shoulder_lift_joint")
    assert lift.exceeded == ("velocity",) and lift.ratio > 1.5
    # the profile of the paper's protocol checks only, as before
    assert ap.plan(task, "ilwr-exact", profile="paper").optimality.kind == "optimum"


def test_an_optimum_within_its_limits_is_returned_bitwise_unchanged_without_a_qp():
    task = ap.paper_task("ur5", via=1.5)
    held, free = ap.plan(task, "ilwr-exact"), ap.plan(task, "ilwr-exact", limits="check")
    assert held.q.tobytes() == free.q.tobytes() and held.qd.tobytes() == free.qd.tobytes()
    assert held.optimality.kind == "optimum" and held.ok
    config = ap.Config()
    dmp = make_dmp("ilwr", task, config)
    problem = problem_of(task, config, dmp, plan_bounds(task.robot, task.joints))
    basis = dmp.initial_basis(task.n_joints, config.basis)
    opt = optimum(dmp, basis, problem)
    same, outside = within_limits(dmp, basis, problem, opt)
    assert same is opt and not outside.any()


def test_the_constrained_optimum_against_an_independent_solver():
    """ilwr-exact under a velocity limit the plan must bind: its cost equals SLSQP's minimum
    of the same quadratic cost on the same affine trajectories (to 1e-5), and it is feasible."""
    from scipy.optimize import minimize

    task = ap.paper_task("scara", via=1.5)
    free = ap.plan(task, "ilwr-exact", limits="check")
    peak = np.abs(free.qd).max(axis=0)
    assert (peak > 0.1).sum() == 2  # q1 and q2 move, the prismatic q3 does not
    cap = np.where(peak > 0, 0.8 * peak, 1.0)  # 80 % of a moving joint's peak: it binds
    res = ap.plan(task, "ilwr-exact", velocity_limit=list(cap))
    assert res.ok and np.all(np.abs(res.qd).max(axis=0) <= cap * (1 + 1e-9))
    assert res.optimality.kind == "limited"
    assert res.cost.total > free.cost.total
    config = ap.Config()
    dmp = make_dmp("ilwr", task, config)
    problem = problem_of(task, config, dmp, plan_bounds(task.robot, task.joints, list(cap)))
    basis = dmp.initial_basis(task.n_joints, config.basis)
    opt = optimum(dmp, basis, problem)
    units, rows = opt.parts[:2]
    cons = opt.constraints
    wp, null = cons.project(np.zeros_like(opt.w)), cons.null
    total = 0.0
    for d in range(task.n_joints):  # per joint: min |M w + b|² s.t. |q̇_i| ≤ cap on w = wp + Z z
        m, b = rows[d, :, 1:], rows[d, :, 0]
        qd = np.moveaxis(units.qd[:, d], 0, -1)  # (N+1, 1+P)
        qd = np.concatenate([qd[:, :1], qd[:, 1:] - qd[:, :1]], axis=1)

        def f(z, d=d, m=m, b=b):
            r = m @ (wp[d] + null[d] @ z) + b
            return r @ r

        def g(z, d=d, qd=qd):
            v = qd[:, 0] + qd[:, 1:] @ (wp[d] + null[d] @ z)
            return np.concatenate([cap[d] - v, cap[d] + v]) / cap[d]

        z0 = np.zeros(null.shape[-1])
        sol = minimize(f, z0, constraints=[{"type": "ineq", "fun": g}], method="SLSQP",
                       options={"maxiter": 500, "ftol": 1e-14})  # fmt: skip
        assert g(sol.x).min() > -1e-6
        total += f(sol.x)
    basis_term = opt.terms.get("basis", 0.0)
    # (ours holds 1 − 1e-7 of each limit, SLSQP its own tolerance: 1.4e-6 apart here)
    assert res.cost.total == pytest.approx(total + basis_term, rel=1e-5)


def test_the_learners_limit_term_is_exactly_zero_within_the_limits_and_positive_outside():
    from alts_pin.core.problem import Bounds, Signals, Targets
    from alts_pin.core.terms import LimitTerm

    n, term = 4, LimitTerm(1e8, onset=0.98)
    inf = np.array([np.inf])
    tg = Targets(
        np.zeros(1), np.zeros(0, int), np.zeros((0, 1)), Bounds(-inf, inf, np.array([2.0]), inf)
    )
    qd = np.array([[[0.0, 1.0, -1.96, 1.9, 0.5]]])  # within 98 % of the limit 2
    zeros = np.zeros_like(qd)
    sig = Signals(n, 0.01, trajectories={"q": zeros, "qd": qd, "qdd": zeros})
    assert not term.step_costs(sig, n, tg).any()
    qd[0, 0, 2] = -2.2  # 1.1 × the limit at state 2, charged to step 1
    got = term.step_costs(sig, n, tg)
    assert got[0, 0, 1] == pytest.approx(1e8 * (1.1 - 0.98) ** 2) and got.sum() == got[0, 0, 1]


def test_time_scaling_slows_velocity_as_one_over_s_and_acceleration_as_one_over_s_squared():
    task = ap.paper_task("ur5", via=1.5)
    base = ap.plan(task, "ilwr-exact", limits="check")
    for s in (1.5, 2.0):
        longer, options = retimed(task, s, limits="check")
        assert longer.duration == pytest.approx(5 * s) and longer.vias[0].t == pytest.approx(
            1.5 * s
        )
        r = ap.plan(longer, "ilwr-exact", **options)
        v = np.abs(base.qd).max(axis=0) / np.abs(r.qd).max(axis=0)
        a = np.abs(base.qdd).max(axis=0) / np.abs(r.qdd).max(axis=0)
        assert v == pytest.approx(np.full(6, s), rel=1e-3)
        assert a == pytest.approx(np.full(6, s**2), rel=0.02)  # the grid's rounding
    with pytest.raises(ap.TaskError, match="positive"):
        stretched(task, 0)
