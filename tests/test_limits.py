"""The limit check: peak velocity, acceleration and position range against the robot's limits."""

import numpy as np
import pytest

import alts_pin as ap
from alts_pin.limits import check_limits


def _check(task, result, **kw):
    return check_limits(
        task.robot, task.joints, result.t, result.q, result.qd, result.qdd, task.q_fixed, **kw
    )


@pytest.fixture(scope="module")
def ur5_fast():
    task = ap.paper_task("ur5", via=0.3)
    return task, ap.plan(task, "ilwr-pi2", seed=0, updates=200, limits="check")


def test_ur5_via_at_0_3_s_drives_shoulder_lift_past_its_velocity_limit(ur5_fast):
    task, result = ur5_fast
    check = _check(task, result)
    assert not check.ok
    worst = max(check.violations, key=lambda j: j.ratio)
    assert worst.joint == "shoulder_lift_joint" and worst.worst == "velocity"
    lift = task.robot.joint_indices(["shoulder_lift_joint"])[0]
    d = task.joints.index("shoulder_lift_joint")
    # the ratio is the peak |q̇| over the URDF's velocity limit, at the step where it happens
    assert worst.velocity_limit == pytest.approx(task.robot.velocity_limit[lift])
    assert worst.ratio == pytest.approx(np.abs(result.qd[:, d]).max() / worst.velocity_limit)
    assert worst.ratio > 1.5
    i = int(np.argmax(np.abs(result.qd[:, d])))
    assert worst.t == pytest.approx(result.t[i]) and 0.0 < worst.t < 0.6


@pytest.mark.parametrize(
    ("robot", "two_via"), [("scara", False), ("planar10", False), ("ur5", False), ("scara", True)]
)
def test_the_paper_tasks_at_their_default_via_times_are_within_limits(robot, two_via):
    task = ap.paper_task(robot, two_via=two_via)
    check = _check(task, ap.plan(task, "alts", seed=0))
    assert check.ok, [(j.joint, j.worst, j.ratio) for j in check.violations]
    assert {j.joint for j in check.joints} >= set(task.joints)
    assert all(0 <= j.ratio <= 1 for j in check.joints)
    assert max(j.ratio for j in check.joints) > 0.1  # the check measured something


def test_acceleration_and_position_limits(ur5_fast):
    task, result = ur5_fast
    peak = np.abs(result.qdd).max(axis=0)
    # a limit just below one joint's peak acceleration: that joint, and only joints at or above
    # the limit, fail on acceleration
    d = int(np.argmax(peak))
    check = _check(task, result, acceleration_limit=0.99 * peak[d])
    by_name = {j.joint: j for j in check.joints}
    assert by_name[task.joints[d]].ratio_of("acceleration") == pytest.approx(1 / 0.99, rel=1e-12)
    assert not by_name[task.joints[d]].ok
    for j, p in zip(task.joints, peak, strict=True):
        assert (by_name[j].ratio_of("acceleration") > 1) == (p > 0.99 * peak[d])
    # positions: a trajectory pushed 1.5 half-widths from the middle of the limits
    q = result.q.copy()
    k = task.robot.joint_indices([task.joints[0]])[0]
    lo, hi = task.robot.lower[k], task.robot.upper[k]
    q[100, 0] = 0.5 * (lo + hi) + 1.5 * 0.5 * (hi - lo)
    moved = check_limits(task.robot, task.joints, result.t, q, result.qd, result.qdd, task.q_fixed)
    first = moved.joints[0]
    assert first.worst == "position" and first.ratio == pytest.approx(1.5) and not first.ok
    assert first.ratio_of("position") == pytest.approx(1.5)
    assert first.t == pytest.approx(result.t[100])


def test_bad_acceleration_limits_are_refused(ur5_fast):
    task, result = ur5_fast
    for bad in (-1.0, [1.0, 2.0], float("nan")):
        with pytest.raises(ap.TaskError, match="acceleration limit"):
            _check(task, result, acceleration_limit=bad)
