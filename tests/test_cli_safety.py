"""Safe plans through the command line: limits and missed vias said loudly, --strict, exports,
the time grid refused up front, outputs checked before planning, robots described."""

import json
import re

import numpy as np
import pytest
from _robots import erd_urdf_path

from alts_pin.cli import main


def _run(capfd, *argv):
    code = main(list(argv))
    cap = capfd.readouterr()
    return code, cap.out, cap.err


def test_ur5_via_at_0_3_s_warns_of_shoulder_lift_and_strict_exits_3(tmp_path, capfd):
    out = tmp_path / "r.json"
    argv = ["plan", "--urdf", "ur5", "--via", "0.3", "--method", "ilwr-exact", "--json", str(out)]
    argv += ["--limits", "check"]  # the plan checked only (held to the limits it has none)
    code, _, err = _run(capfd, *argv)
    assert code == 0
    line = next(x for x in err.splitlines() if "shoulder_lift_joint" in x)
    assert re.match(
        r"alts-pin: warning: joint shoulder_lift_joint: \|velocity\| [\d.]+ is [\d.]+x its limit "
        r"3\.15 \(worst at t = 0\.\d\d s\)",
        line,
    ), line
    ratio = float(re.search(r"is ([\d.]+)x", line).group(1))
    saved = json.loads(out.read_text())
    assert saved["ok"] is False
    lift = next(j for j in saved["limits"]["joints"] if j["joint"] == "shoulder_lift_joint")
    assert lift["ratio"] == pytest.approx(ratio, abs=0.005) and lift["worst"] == "velocity"
    out.unlink()
    code, _, err = _run(capfd, *argv, "--strict")
    assert code == 3 and out.exists()  # the file is written all the same
    assert err.strip().splitlines()[-1] == (
        "alts-pin: error: the plan is not safe to run as it is (--strict)"
    )


@pytest.mark.parametrize("robot", ["scara", "planar10", "ur5"])
def test_the_paper_tasks_are_ok_at_their_default_via_time(robot, capfd):
    code, _, err = _run(capfd, "plan", "--urdf", robot, "--method", "ilwr-exact", "--strict")
    assert code == 0 and "warning" not in err, err


def test_a_missed_via_is_a_warning_and_the_tolerance_an_option(tmp_path, capfd):
    argv = ["plan", "--urdf", "scara", "--method", "ilwr-pi2", "--updates", "5"]
    argv += ["--profile", "eq31"]  # soft vias: the default's exact vias are never missed
    code, _, err = _run(capfd, *argv, "--strict")
    assert code == 3 and re.search(r"warning: via at 1\.5 s missed by \S+ rad / \S+ mm", err)
    code, _, err = _run(capfd, *argv, "--strict", "--via-tolerance", "10,1000")
    assert code == 0 and "missed" not in err


def test_csv_and_trajectory_exports_and_the_csv_reads_back_as_a_demonstration(tmp_path, capfd):
    csv, traj, yaml = tmp_path / "p.csv", tmp_path / "t.json", tmp_path / "t.yaml"
    base = ["plan", "--urdf", "scara", "--method", "ilwr-exact"]
    code, out, _ = _run(
        capfd,
        *base,
        "--csv",
        str(csv),
        "--trajectory",
        str(traj),
        "--json",
        str(tmp_path / "r.json"),
    )
    assert code == 0 and f"wrote {csv}" in out and f"wrote {traj}" in out
    msg = json.loads(traj.read_text())
    assert msg["joint_names"] == ["q1", "q2", "q3"] and len(msg["points"]) == 501
    assert msg["points"][-1]["time_from_start"] == {"sec": 5, "nanosec": 0}
    assert _run(capfd, *base, "--trajectory", str(yaml))[0] == 0
    assert yaml.read_text().startswith("header:\n")
    code, out, err = _run(capfd, *base, "--demo", str(csv), "--json", str(tmp_path / "d.json"))
    assert code == 0, err
    demo = np.asarray(json.loads((tmp_path / "d.json").read_text())["demo"])
    planned = np.asarray(json.loads((tmp_path / "r.json").read_text())["q"])
    np.testing.assert_allclose(demo, planned, atol=1e-12)  # the plan became the demonstration


@pytest.mark.parametrize(
    ("argv", "pattern", "code"),
    [
        (["--set", "tau_x=0.01"], r"too coarse .* grow the motion by \S+x.* use dt <= \S+ s", 1),
        (["--duration", "0.5"], r"has 50 time steps .* at least 100: use dt <= 0.005 s", 1),
    ],
)
def test_a_grid_the_integrator_cannot_follow_is_refused_before_planning(argv, pattern, code, capfd):
    base = ["plan", "--urdf", "scara", "--start", "0,0,0,0", "--goal", "0.5,0.5,0,0"]
    got, out, err = _run(capfd, *base, *argv)
    assert got == code and re.search(pattern, err), err
    assert "updates" not in out  # nothing was planned


@pytest.mark.parametrize(
    ("outputs", "pattern", "code"),
    [
        (["--json", "TMP/a.out", "--html", "TMP/a.out"], "name the same file", 2),
        (["--json", ""], "give a file name", 2),
        (["--csv", "TMP"], "is a folder", 1),
        (["--json", "/proc/x/y.json"], "cannot write in", 1),
    ],
)
def test_outputs_are_checked_before_planning(outputs, pattern, code, tmp_path, capfd):
    outputs = [x.replace("TMP", str(tmp_path)) for x in outputs]
    got, out, err = _run(capfd, "plan", "--urdf", "scara", "--method", "alts", *outputs)
    assert got == code and pattern in err and err.count("\n") == 1, err
    assert "updates" not in out and list(tmp_path.iterdir()) == []


def test_version_and_robots_description(capfd):
    code, out, _ = _run(capfd, "--version")
    assert code == 0 and re.fullmatch(r"alts-pin \d+\.\d+\.\d+\S*\n", out)
    code, out, _ = _run(capfd, "robots", "--urdf", erd_urdf_path("panda"))
    assert code == 0 and "panda_hand_tcp" in out
    assert all(f"panda_joint{k}" in out for k in range(1, 8)) and "panda_finger_joint2" in out


def test_ik_from_seeds_a_custom_task(capfd):
    base = [
        "plan",
        "--urdf",
        "ur5",
        "--task-only",
        "--start",
        "0.3,0.1,0.4",
        "--goal",
        "0.2,0.3,0.3",
    ]
    code, _, err = _run(capfd, *base, "--ik-from", "0,-1.2,1.2,-1.5,-1.5,0")
    assert code == 0, err
    code, _, err = _run(capfd, "plan", "--urdf", "ur5", "--ik-from", "0,0,0,0,0,0")
    assert code == 2 and "apply only with --start/--goal" in err


def test_show_says_when_the_urdf_changed_since_the_plan(tmp_path, capfd):
    from alts_pin.urdfgen import planar_urdf

    urdf = tmp_path / "arm.urdf"
    urdf.write_text(planar_urdf(3))
    out = tmp_path / "r.json"
    plan = ["plan", "--urdf", str(urdf), "--start", "0,0,0", "--goal", "0.5,0.5,0.5"]
    assert _run(capfd, *plan, "--method", "ilwr-exact", "--json", str(out))[0] == 0
    code, _, err = _run(capfd, "show", str(out))
    assert code == 0 and "warning" not in err
    urdf.write_text(planar_urdf(3, link=0.2))  # edited since
    code, _, err = _run(capfd, "show", str(out))
    assert code == 0 and f"the robot's URDF {urdf} has changed since this plan was made" in err


def test_progress_bar_on_request_and_nothing_on_a_pipe(capfd):
    import alts_pin as ap
    import alts_pin.cli.plan as cli_plan

    base = ["plan", "--urdf", "scara", "--method", "ilwr-pi2", "--updates", "30"]
    code, _, err = _run(capfd, *base)
    assert code == 0 and "PI² updates" not in err  # stderr is not a terminal here
    task = ap.paper_task("scara")
    with cli_plan._progress_bar(True, delay=0.0) as tick:  # the bar the CLI shows after 1 s
        ap.plan(task, "ilwr-pi2", updates=30, progress=tick)
    err = capfd.readouterr().err
    assert "PI² updates" in err and "30/30" in err
