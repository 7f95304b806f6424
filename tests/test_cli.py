"""The `alts-pin` command line: listing, generating, resolving tasks, one-line errors."""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from alts_pin.cli import main
from alts_pin.urdfgen import GENERATORS, planar_urdf

ROOT = Path(__file__).resolve().parents[1]


def _rows(out: str) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Parse the point table of `plan`: label -> (position mm, q rad)."""
    rows = {}
    for line in out.splitlines():
        m = re.match(r"^(start|via \d+|goal)\s+[\d.]+\s+(.+?,.+?,\s*\S+)\s+([-+].*)$", line)
        if m:
            xyz = np.array([float(x) for x in m.group(2).split(",")])
            rows[m.group(1)] = (xyz, np.array([float(x) for x in m.group(3).split()]))
    return rows


def _one_error_line(err: str) -> str:
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("alts-pin: error: "), err
    return lines[0]


def test_robots_lists_names(capfd):
    assert main(["robots"]) == 0
    out = capfd.readouterr().out
    assert re.search(r"^ur5\s+6 DOF\s+frame tool0", out, re.M)
    assert re.search(r"^scara\s+4 DOF\s+frame ee", out, re.M)
    assert re.search(r"^planar10\s+10 DOF\s+frame ee", out, re.M)


def test_robots_generate(tmp_path, capfd):
    assert main(["robots", "--generate", "--out", str(tmp_path)]) == 0
    assert "wrote" in capfd.readouterr().out
    for name, gen in GENERATORS.items():
        assert (tmp_path / f"{name}.urdf").read_text(encoding="utf-8") == gen()


def test_plan_ur5_prints_joint_task(capfd):
    assert main(["plan", "--task-only", "--urdf", "ur5", "--via", "1.5"]) == 0
    cap = capfd.readouterr()
    assert cap.err == ""
    rows = _rows(cap.out)
    assert list(rows) == ["start", "via 1", "goal"]
    # Printed in the world frame: the paper's base-frame points with x and y negated.
    assert rows["start"][0] == pytest.approx([-83.88, 175.09, 601.31], abs=0.01)
    assert rows["via 1"][0] == pytest.approx([325.92, 552.71, 231.54], abs=0.01)
    assert rows["goal"][0] == pytest.approx([-91.23, 630.98, -296.22], abs=0.01)
    assert all(q.shape == (6,) for _, q in rows.values())
    assert "shoulder_pan_joint" in cap.out


def test_plan_scara_two_via(capfd):
    assert main(["plan", "--task-only", "--urdf", "scara", "--task", "two-via"]) == 0
    out = capfd.readouterr().out
    rows = _rows(out)
    assert rows["via 1"][1] == pytest.approx([0.5, 0.2, 0.0])
    assert rows["via 2"][1] == pytest.approx([0.2, 0.8, 0.0])
    assert "held joints: q4 = 0" in out


def test_plan_custom_points_on_foreign_urdf(tmp_path, capfd):
    p = tmp_path / "three.urdf"
    p.write_text(planar_urdf(3, 0.1))
    args = ["plan", "--task-only", "--urdf", str(p), "--start", "0,0,0", "--goal", "0.5,0.5,0.5"]
    # 3 planned joints: 3 values are joint values ...
    assert main([*args, "--via-point", "0.1,0.2,0.3", "--via", "1"]) == 0
    rows = _rows(capfd.readouterr().out)
    assert rows["via 1"][1] == pytest.approx([0.1, 0.2, 0.3])
    # ... unless --cartesian: then every 3-value point is a position in m.
    cart = ["plan", "--task-only", "--urdf", str(p), "--cartesian", "--start", "0.3,0,0"]
    assert main([*cart, "--goal", "0.2,0.1,0", "--via-point", "0.25,-0.05,0", "--via", "2"]) == 0
    rows = _rows(capfd.readouterr().out)
    assert rows["via 1"][0] == pytest.approx([250.0, -50.0, 0.0], abs=0.01)


def test_plan_negative_values_and_subset(capfd):
    code = main(
        [
            "plan",
            "--task-only",
            "--urdf",
            "scara",
            "--joints",
            "q1,q2",
            "--start",
            "-0.1,0.2",
            "--goal",
            "0.3,0.4",
        ]
    )
    assert code == 0
    out = capfd.readouterr().out
    assert "planned joints: q1, q2" in out and "held joints: q3 = 0, q4 = 0" in out
    assert _rows(out)["start"][1] == pytest.approx([-0.1, 0.2])


def test_help_exits_zero(capfd):
    assert main(["--help"]) == 0
    assert "plan" in capfd.readouterr().out


@pytest.mark.parametrize(
    ("argv", "pattern", "code"),
    [
        (["plan", "--urdf", "ur6"], r"unknown robot 'ur6'.*ur5, scara, planar10", 1),
        (["plan", "--urdf", "MISSING/none.urdf"], r"URDF file not found", 1),
        (["plan", "--urdf", "BAD_XML"], r"malformed URDF .*not well-formed XML", 1),
        (["plan", "--urdf", "BAD_URDF"], r"malformed URDF .*does not specify limits", 1),
        (["plan", "--urdf", "scara", "--frame", "hand"], r"no frame 'hand'.*ee", 1),
        (
            ["plan", "--urdf", "scara", "--start", "0,0", "--goal", "0,0,0,0"],
            r"start: expected 4 joint values \(q1, q2, q3, q4\).*got 2",
            1,
        ),
        (
            ["plan", "--urdf", "scara", "--start", "nan,0,0,0", "--goal", "0,0,0,0"],
            r"start: values must be finite",
            1,
        ),
        (
            ["plan", "--urdf", "scara", "--start", "0,0,0,0", "--goal", "0,inf,0,0"],
            r"goal: values must be finite",
            1,
        ),
        (
            [
                *("plan", "--urdf", "scara", "--start", "0,0,0,0", "--goal", "0,0,0,0"),
                *("--via-point", "1,0,0.1", "--via", "2"),
            ],
            r"via at 2 s: IK .*stayed \d+\.\d+ mm away",
            1,
        ),
        (["plan", "--urdf", "ur5", "--via", "1.234"], r"not on the dt = 0.01 s grid", 1),
        (["plan", "--urdf", "ur5", "--task", "two-via"], r"no two-via task for ur5", 1),
        (["plan", "--urdf", "THREE"], r"paper has no task for robot .*give start/goal", 1),
        (["plan", "--urdf", "scara", "--duration", "4"], r"paper's tasks take 5 s at dt = 0.01", 1),
        (
            [
                *("plan", "--urdf", "THREE", "--start", "0,0,0", "--goal", "1,1,1"),
                *("--via-point", "0,0,0", "--via-point", "1,0,0"),
            ],
            r"2 via points but no via time",
            1,
        ),
        (
            ["plan", "--urdf", "scara", "--start", "0,x", "--goal", "0"],
            r"--start: expected comma-separated",
            2,
        ),
        (["plan", "--urdf", "scara", "--start", "0,0,0,0"], r"needs both --start and --goal", 2),
        (["plan", "--urdf", "scara", "--task", "three-via"], r"invalid choice", 2),
        (["plan"], r"plan needs --urdf NAME|PATH \(or --task-file\)", 2),
        (["fly"], r"invalid choice", 2),
        ([], r"choose a command", 2),
    ],
)
def test_bad_input_one_line(argv, pattern, code, tmp_path, capfd):
    (tmp_path / "bad.urdf").write_text('<robot name="x"><link name="a"')
    (tmp_path / "nolim.urdf").write_text(
        '<robot name="x"><link name="a"/><link name="b"/>'
        '<joint name="j" type="revolute"><parent link="a"/><child link="b"/></joint></robot>'
    )
    (tmp_path / "three.urdf").write_text(planar_urdf(3))
    subst = {
        "BAD_XML": tmp_path / "bad.urdf",
        "BAD_URDF": tmp_path / "nolim.urdf",
        "THREE": tmp_path / "three.urdf",
        "MISSING/none.urdf": tmp_path / "missing" / "none.urdf",
    }
    argv = [str(subst.get(a, a)) for a in argv]
    assert main(argv) == code
    cap = capfd.readouterr()  # fd-level: also catches C-level (urdfdom) output
    line = _one_error_line(cap.err)
    assert re.search(pattern, line), line
    assert cap.out == ""


def test_subprocess_errors_are_one_line(tmp_path):
    bad = tmp_path / "nolim.urdf"
    bad.write_text(
        '<robot name="x"><link name="a"/><link name="b"/>'
        '<joint name="j" type="revolute"><parent link="a"/><child link="b"/></joint></robot>'
    )
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    for argv, pattern in [
        (["plan", "--urdf", "nosuchrobot"], "unknown robot 'nosuchrobot'"),
        (["plan", "--urdf", str(bad)], "does not specify limits"),
    ]:
        proc = subprocess.run(
            [sys.executable, "-m", "alts_pin", *argv],
            capture_output=True,
            text=True,
            env=env,
            cwd=tmp_path,
            timeout=60,
        )
        assert proc.returncode == 1
        assert "Traceback" not in proc.stderr
        assert pattern in _one_error_line(proc.stderr)
        assert proc.stdout == ""


def test_plan_prints_a_summary_and_writes_json(tmp_path, capfd):
    out = tmp_path / "r.json"
    args = ["plan", "--urdf", "scara", "--via", "1.5", "--method", "ilwr-pi2", "--updates", "15"]
    assert main([*args, "--set", "anneal=0.1", "--json", str(out)]) == 0
    text = capfd.readouterr().out
    assert "ilwr-pi2, seed 0: 15 updates" in text
    assert re.search(r"cost \d\.\d+e\+\d+ \(demonstration", text)
    assert re.search(r"via at 1\.50 s: \S+ rad, \S+ mm", text) and "goal:" in text
    raw = json.loads(out.read_text())
    assert raw["method"] == "ilwr-pi2" and raw["config"]["anneal"] == 0.1
    assert raw["config"]["updates"] == 15 and len(raw["history"]) == 15
    assert re.search(
        r"^cost \d\.\d+e\d+ = \d+\.\d\d× the optimum of its basis \(\d\.\d+e\d+; --method "
        r"ilwr-exact reaches it\); that basis is within \d\.?\d* % of any DMP trajectory$",
        text,
        re.M,
    ), text
    assert raw["optimality"]["optimum"] <= raw["cost"]["total"]
    # `show` prints the same summary, certificate included; a file from before it has none
    assert main(["show", str(out)]) == 0
    shown = capfd.readouterr().out
    assert "the optimum of its basis" in shown and "ilwr-pi2, seed 0: 15 updates" in shown
    del raw["optimality"]
    old = tmp_path / "old.json"
    old.write_text(json.dumps(raw))
    assert main(["show", str(old)]) == 0
    shown = capfd.readouterr().out
    assert "optimum" not in shown and "via at 1.50 s" in shown


def test_plan_ilwr_exact_is_its_optimum(tmp_path, capfd):
    out = tmp_path / "r.json"
    argv = ["plan", "--urdf", "scara", "--via", "1.5", "--method", "ilwr-exact", "--json", str(out)]
    argv += ["--profile", "eq31"]
    assert main(argv) == 0
    text = capfd.readouterr().out
    assert "ilwr-exact, seed 0: weights solved exactly, no rollouts;" in text
    assert re.search(r"ms certificate\)", text)
    assert re.search(
        r"^cost \d\.\d+e\d+ = the optimum of its basis; that basis is within 0\.0\d+ % of any "
        r"DMP trajectory$",
        text,
        re.M,
    ), text
    raw = json.loads(out.read_text())
    o = raw["optimality"]
    assert abs(raw["cost"]["total"] / o["optimum"] - 1) <= 1e-9 and o["basis_gap"] <= 5e-3
    assert raw["rollouts"] == 0 and raw["history"] == []


@pytest.mark.parametrize(
    ("extra", "pattern"),
    [
        (["--set", "anneel=0.1"], r"unknown option 'anneel'; did you mean 'anneal'"),
        (["--set", "anneal"], r"expected KEY=VALUE"),
        (["--set", "anneal=abc"], r"anneal: expected a number"),
        (["--updates", "0"], r"updates must be in \[1, 100000\], got 0"),
        (["--method", "pi2"], r"invalid choice"),
        (["--profile", "ours"], r"invalid choice"),
        (["--set", "profile=ours"], r"unknown profile 'ours'; known: default, eq31, paper"),
        (["--set", "learner=cma"], r"learner must be one of pibb, pi2"),
        (["--demo", "/nonexistent.csv"], r"demonstration file not found: "),
    ],
)
def test_bad_planner_options_get_one_line(extra, pattern, capfd):
    code = main(["plan", "--urdf", "scara", *extra])
    err = capfd.readouterr().err
    assert code != 0 and err.count("\n") == 1 and re.search(pattern, err), err


def test_the_paper_profile_is_the_papers_protocol_from_the_command_line(tmp_path, capfd):
    args = ["plan", "--urdf", "scara", "--via", "1.5", "--method", "ilwr-pi2", "--updates", "30"]
    files = {}
    for name, extra in (
        ("flag", ["--profile", "paper"]),
        ("set", ["--set", "profile=paper"]),
        ("default", []),
    ):
        files[name] = tmp_path / f"{name}.json"
        assert main([*args, *extra, "--json", str(files[name])]) == 0
    text = capfd.readouterr().out
    flag, by_set, ours = (json.loads(files[n].read_text()) for n in ("flag", "set", "default"))
    assert flag["q"] == by_set["q"] and flag["config"]["learner"] == "pi2"
    assert flag["config"]["anneal"] == 0.01 and flag["best_update"] is None
    assert ours["config"]["learner"] == "pibb" and ours["q"] != flag["q"]
    assert 1 <= ours["best_update"] <= 30
    best = ours["history"][ours["best_update"] - 1]["cost"]
    assert best == min(h["cost"] for h in ours["history"])
    assert ours["cost"]["total"] == pytest.approx(best, rel=1e-9)
    assert f"the answer is the policy of update {ours['best_update']}" in text
