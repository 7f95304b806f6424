"""The complete verdict (issue 19, item 3): every exceeded limit of every joint, joints without a
known velocity limit unverified and not ok, limits given by the user, and the same verdict from
`plan`, `show`, the HTML page and the notebook display."""

import json
import re

import numpy as np
import pytest

import alts_pin as ap
from alts_pin.cli import main
from alts_pin.result import verdict
from alts_pin.urdfgen import planar_urdf

# A two-joint arm (±π, 2 rad/s): from 0 to (2.5, 1) in 1 s through (3.1, 0.2) at 0.5 s, q1
# overshoots its upper limit while running 4× its velocity limit.
START, GOAL, VIA = "0,0", "2.5,1", "3.1,0.2"
FAST = [
    "--method",
    "ilwr-exact",
    "--duration",
    "1",
    "--limits",
    "check",
]  # the verdict of plans as made


def _run(capfd, *argv):
    code = main([str(a) for a in argv])
    cap = capfd.readouterr()
    return code, cap.out, cap.err


def _warnings(err: str) -> list[str]:
    return [x for x in err.splitlines() if x.startswith("alts-pin: warning: ")]


@pytest.fixture
def arm(tmp_path):
    path = tmp_path / "arm.urdf"
    path.write_text(planar_urdf(2))
    return path


@pytest.fixture
def slack_arm(tmp_path):
    """The same arm with no velocity limit in its URDF (velocity="0")."""
    path = tmp_path / "slack.urdf"
    path.write_text(planar_urdf(2).replace('velocity="2"', 'velocity="0"'))
    return path


def _task(path, **kw):
    robot = ap.load_robot(path)
    return ap.make_task(robot, [0.0, 0.0], [2.5, 1.0], [(0.5, [3.1, 0.2])], duration=1.0, **kw)


def test_every_exceeded_limit_of_a_joint_is_listed_not_only_the_worst(arm):
    task = _task(arm)
    # the paper's formulation: its plan of this task is the one these numbers were read from
    res = ap.plan(task, "ilwr-exact", acceleration_limit=50.0, profile="eq31")
    q1 = next(j for j in res.limits.joints if j.joint == "q1")
    # independently from the trajectory: q1 passes π, runs past 2 rad/s and 50 rad/s²
    assert res.q[:, 0].max() - np.pi == pytest.approx(0.109, abs=0.005)
    assert np.abs(res.qd[:, 0]).max() / 2.0 == pytest.approx(q1.ratio_of("velocity"), rel=1e-12)
    assert np.abs(res.qdd[:, 0]).max() / 50.0 > 1.2
    assert q1.exceeded == ("position", "velocity", "acceleration") and q1.worst == "velocity"
    at = {kind: q1.time_of(kind) for kind in q1.exceeded}
    i = int(np.argmax(res.q[:, 0]))
    assert at["position"] == pytest.approx(res.t[i]) and at["velocity"] != at["position"]
    lines = [w for w in res.warnings if w.startswith("joint q1:")]
    assert len(lines) == 3 and not res.ok
    assert re.search(r"position range \[0, 3\.2\d+\] leaves \[-3\.142, 3\.142\] by 0\.1", lines[0])
    assert "|velocity| " in lines[1] and "x the limit 50 " in lines[2]
    assert any(w.startswith("joint q2: |velocity|") for w in res.warnings)  # the other joint
    assert verdict.summary(res).startswith("NOT OK: 4 limits exceeded (q1 position 1.03x, q1 ")


def test_the_cli_lists_them_too_and_the_json_keeps_each_time(arm, tmp_path, capfd):
    out = tmp_path / "r.json"
    argv = ["plan", "--urdf", arm, "--start", START, "--goal", GOAL, "--via-point", VIA]
    code, stdout, err = _run(capfd, *argv, "--via", "0.5", *FAST, "--json", out)
    assert code == 0
    q1 = [w for w in _warnings(err) if "joint q1:" in w]
    assert [re.search(r"(position|velocity|acceleration)", w).group(1) for w in q1] == [
        "position",
        "velocity",
    ]  # no acceleration limit given: not checked, and the verdict says so
    assert "verdict: NOT OK: 3 limits exceeded (q1 position" in stdout
    saved = json.loads(out.read_text())["limits"]["joints"][0]
    assert saved["position_t"] is not None and saved["acceleration_t"] is None
    assert ap.Result.from_json(out).limits.joints[0].exceeded == ("position", "velocity")


def test_a_joint_without_a_velocity_limit_is_unverified_and_not_ok(slack_arm):
    res = ap.plan(_task(slack_arm), "ilwr-exact")
    assert not res.ok and not res.limits.ok
    assert [j.joint for j in res.limits.joints if j.unverified] == ["q1", "q2"]
    assert all(j.velocity_limit is None and j.velocity_t is None for j in res.limits.joints)
    line = next(w for w in res.warnings if w.startswith("joint q1 is unverified"))
    peak = np.abs(res.qd[:, 0]).max()
    assert f"its |velocity| {peak:.4g} was not checked; give one with --velocity-limit" in line
    assert "2 joints unverified, no velocity limit known (q1, q2)" in verdict.summary(res)
    # a limit given for all joints, or one per joint, verifies them
    given = ap.plan(_task(slack_arm), "ilwr-exact", velocity_limit=[20.0, 10.0])
    assert [j.velocity_limit for j in given.limits.joints] == [20.0, 10.0]
    assert not any(j.unverified for j in given.limits.joints)
    with pytest.raises(ap.TaskError, match=r"velocity limit: expected one positive value or 2"):
        ap.plan(_task(slack_arm), "ilwr-exact", velocity_limit=[1.0, 2.0, 3.0])


def test_a_joint_that_does_not_move_needs_no_velocity_limit(slack_arm):
    robot = ap.load_robot(slack_arm)
    task = ap.make_task(robot, [0.0], [0.5], joints=["q1"], duration=1.0)
    res = ap.plan(task, "ilwr-exact", velocity_limit=5.0)
    assert [j.joint for j in res.limits.joints] == ["q1"]  # q2 is held still: nothing to check
    assert res.ok and verdict.passed(res)


def test_an_unverified_joint_makes_strict_exit_3_until_a_limit_is_given(slack_arm, capfd):
    argv = ["plan", "--urdf", slack_arm, "--start", "0,0", "--goal", "0.5,0.5", *FAST, "--strict"]
    code, out, err = _run(capfd, *argv)
    assert code == 3 and "verdict: NOT OK: 2 joints unverified" in out
    assert sum("is unverified: it has no velocity limit in the URDF" in w for w in _warnings(err))
    assert err.strip().splitlines()[-1].endswith("is not safe to run as it is (--strict)")
    code, out, err = _run(capfd, *argv, "--velocity-limit", "3")
    assert code == 0 and "warning" not in err and "verdict: ok: 2 joints within" in out
    code, _, err = _run(capfd, *argv, "--velocity-limit", "3,0.1")  # q2 too slow for 0.1
    assert code == 3 and "joint q2: |velocity| " in err and "x its limit 0.1 " in err
    code, _, err = _run(capfd, *argv, "--velocity-limit", "1,2,3")
    assert code == 1 and "velocity limit: expected one positive value or 2" in err


@pytest.mark.parametrize(
    ("name", "start", "goal", "unverified"),
    [
        ("double_pendulum_continuous", "0,0", "1,1", "joint1, joint2"),  # velocity="0"
        ("bravo7_gripper", "0,0.5,0.5,0,0.5,0", "1,1,1,1,1,1", "joint1, joint4, joint6"),
    ],
)
def test_example_robot_data_arms_without_velocity_limits(name, start, goal, unverified, capfd):
    from _robots import erd_urdf_path

    argv = ["plan", "--urdf", erd_urdf_path(name), "--start", start, "--goal", goal, *FAST]
    argv[argv.index("--duration") + 1] = (
        "10"  # 10 s: within the Bravo's 0.5 rad/s where it has a limit
    )
    code, out, err = _run(capfd, *argv, "--strict")
    assert code == 3 and f"unverified, no velocity limit known ({unverified})" in out
    assert len(_warnings(err)) == unverified.count(",") + 1
    code, out, err = _run(capfd, *argv, "--strict", "--velocity-limit", "1")
    assert code == 0 and "warning" not in err


def test_a_given_velocity_limit_tightens_the_urdfs_and_never_loosens_it():
    task = ap.paper_task("ur5")
    ok = ap.plan(task, "ilwr-exact", velocity_limit=100.0)
    assert ok.ok and {j.velocity_limit for j in ok.limits.joints} == {3.15, 3.2}
    slow = ap.plan(task, "ilwr-exact", velocity_limit=0.5, limits="check")
    over = {j.joint for j in slow.limits.joints if "velocity" in j.exceeded}
    peaks = {j.joint: j.peak_velocity for j in slow.limits.joints}
    assert over == {n for n, p in peaks.items() if p > 0.5} and len(over) >= 2
    assert sum(w.endswith(")") and "x its limit 0.5 " in w for w in slow.warnings) == len(over)


def test_show_prints_the_verdict_and_warnings_of_plan_and_strict_exits_3(tmp_path, capfd):
    out = tmp_path / "r.json"
    plan = ["plan", "--urdf", "ur5", "--via", "0.3", "--method", "ilwr-exact", "--json", out]
    plan += ["--limits", "check"]
    code, planned, err = _run(capfd, *plan)
    said = _warnings(err)
    assert code == 0 and any("shoulder_lift_joint: |velocity|" in w for w in said)
    code, shown, err = _run(capfd, "show", out)
    assert code == 0 and _warnings(err) == said  # the same lines as plan
    head = next(x for x in planned.splitlines() if x.startswith("verdict: "))
    assert head.startswith("verdict: NOT OK: ") and head in shown.splitlines()
    code, _, err = _run(capfd, "show", out, "--strict")
    assert code == 3 and _warnings(err) == said
    assert err.strip().splitlines()[-1] == (
        "alts-pin: error: the plan is not safe to run as it is (--strict)"
    )
    good = tmp_path / "ok.json"
    assert _run(capfd, "plan", "--urdf", "ur5", "--method", "ilwr-exact", "--json", good)[0] == 0
    code, shown, err = _run(capfd, "show", good, "--strict")
    assert code == 0 and "warning" not in err and "verdict: ok: 6 joints within" in shown


def test_show_strict_judges_files_written_before_the_complete_verdict(slack_arm, tmp_path, capfd):
    out = tmp_path / "r.json"
    robot = ap.load_robot(slack_arm)
    ap.plan(ap.make_task(robot, [0.0, 0.0], [0.5, 0.5]), "ilwr-exact").to_json(out)
    data = json.loads(out.read_text())
    data["ok"], data["warnings"] = True, []  # what such a plan said before it was unverified
    for j in data["limits"]["joints"]:
        for key in ("position_t", "velocity_t", "acceleration_t"):
            del j[key]
    out.write_text(json.dumps(data))
    code, shown, _ = _run(capfd, "show", out, "--strict")
    assert code == 3 and "verdict: NOT OK: 2 joints unverified" in shown
    data["limits"], data["ok"] = None, None  # written before plans were checked at all
    out.write_text(json.dumps(data))
    code, shown, err = _run(capfd, "show", out, "--strict")
    assert code == 3 and "verdict: not checked" in shown
    assert err.strip().endswith("the plan holds no verdict to check (--strict)")


def test_the_page_and_the_notebook_show_the_verdict(arm):
    from alts_pin import viz

    res = ap.plan(_task(arm), "ilwr-exact", profile="eq31")
    cell = res._repr_html_()
    assert cell.index("verdict: NOT OK") < cell.index("cost ")
    assert cell.count("<li>") == len(res.warnings) >= 4
    page = viz.animate(res).static_html()
    box = re.search(r'<div id="alts-pin-verdict"[^>]*>(.*?)</div></div>', page, re.S).group(1)
    assert "verdict: NOT OK: 3 limits exceeded" in box and "#c62828" in box
    assert all(f"<li>{w}</li>" in box for w in res.warnings if "<" not in w)
    fine = ap.plan(ap.paper_task("scara"), "ilwr-exact")
    box = re.search(r'<div id="alts-pin-verdict".*?</div></div>', viz.animate(fine).static_html())
    assert "verdict: ok: 3 joints within position and velocity limits" in box.group(0)
    assert "<li>" not in box.group(0) and "#1a7f37" in box.group(0)
