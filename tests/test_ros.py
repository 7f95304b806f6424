"""ROS-ready exports (issue 23 item 1): `--trajectory -` pipes YAML that yaml.safe_load reads,
rosbags' Humble and Jazzy typestores build it into a JointTrajectory that serialises and reads
back bit for bit, and the checks of joint_trajectory_controller hold (tests/_ros.py)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from _ros import JOINT_TRAJECTORY, build, problems
from rosbags.typesys import Stores, get_typestore

import alts_pin as ap
from alts_pin import export
from alts_pin.cli import main

ROOT = Path(__file__).resolve().parents[1]
UR5_JOINTS = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
              "wrist_2_joint", "wrist_3_joint"]  # fmt: skip


def _cli(*argv: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "alts_pin", *argv],
        capture_output=True, text=True, timeout=300,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )  # fmt: skip


def test_the_readme_pipe_reads_as_yaml():
    # the issue's own line: alts-pin plan --urdf ur5 --via 1.5 --trajectory - | python -c ...
    line = (
        f"{sys.executable} -m alts_pin plan --urdf ur5 --via 1.5 --trajectory - | "
        f"{sys.executable} -c 'import sys, yaml; m = yaml.safe_load(sys.stdin); "
        'print(len(m["points"]), m["joint_names"][0])\''
    )
    proc = subprocess.run(
        line, shell=True, capture_output=True, text=True, timeout=300,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-600:]
    assert proc.stdout.split() == ["501", "shoulder_pan_joint"]
    assert "cost" in proc.stderr and "wrote" not in proc.stdout  # the summary went to stderr


@pytest.fixture(scope="module")
def exported():
    proc = _cli("plan", "--urdf", "ur5", "--via", "1.5", "--method", "ilwr-exact",
                "--trajectory", "-", "--frame-id", "base_link", "--stamp", "12.25")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    return yaml.safe_load(proc.stdout)


@pytest.mark.parametrize("store", [Stores.ROS2_HUMBLE, Stores.ROS2_JAZZY])
def test_the_export_builds_a_joint_trajectory_that_round_trips_bitwise(store, exported):
    types = get_typestore(store)
    msg = build(types, JOINT_TRAJECTORY, exported)
    raw = types.serialize_cdr(msg, JOINT_TRAJECTORY)
    back = types.deserialize_cdr(raw, JOINT_TRAJECTORY)
    assert types.serialize_cdr(back, JOINT_TRAJECTORY) == raw
    assert back.joint_names == UR5_JOINTS and back.header.frame_id == "base_link"
    assert (back.header.stamp.sec, back.header.stamp.nanosec) == (12, 250_000_000)
    for key in ("positions", "velocities", "accelerations"):
        mine = np.array([p[key] for p in exported["points"]])
        theirs = np.array([getattr(p, key) for p in back.points])
        assert mine.tobytes() == theirs.tobytes()  # bit for bit


def test_the_controller_takes_the_default_plan_as_it_is(exported):
    found = problems(exported, UR5_JOINTS)
    assert found == []  # the default plans end at rest (issue 14): the controller takes them


def _synthetic(final_velocity: float) -> dict:
    t = np.linspace(0.0, 2.0, 21)
    q = np.stack([np.sin(t), t**2]).T
    points = [
        {"positions": q[k].tolist(), "velocities": [0.0, 0.0] if k in (0, 20) else [0.5, 0.1],
         "accelerations": [0.0, 0.0], "effort": [],
         "time_from_start": {"sec": int(t[k]), "nanosec": round((t[k] % 1) * 1e9)}}
        for k in range(21)
    ]  # fmt: skip
    points[-1]["velocities"] = [final_velocity, 0.0]
    return {"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},
            "joint_names": ["a", "b"], "points": points}  # fmt: skip


def test_the_validator_passes_a_trajectory_at_rest_and_reports_a_moving_end():
    assert problems(_synthetic(0.0), ["a", "b"]) == []
    assert problems(_synthetic(1e-4)) == ["joint a: velocity 0.0001 at the last point is not zero"]
    bad = _synthetic(0.0)
    bad["points"][5]["time_from_start"] = bad["points"][4]["time_from_start"]
    bad["points"][7]["velocities"] = [0.0]
    bad["joint_names"] = ["a", "a"]
    assert problems(bad) == [
        "joint names must be distinct and non-empty: ['a', 'a']",
        "point 5: time_from_start does not increase strictly",
        "point 7: 1 velocities for 2 joints",
    ]


def test_thinning_keeps_the_ends_and_vias_exactly(tmp_path, capsysbinary):
    res = ap.plan(ap.paper_task("scara", via=(1.23,)), "ilwr-exact")
    for option, value, count in (("--points", "7", 7), ("--rate", "3", None)):
        out = tmp_path / f"thin{option}.yaml"
        argv = ["plan", "--urdf", "scara", "--via", "1.23", "--method", "ilwr-exact",
                "--trajectory", str(out), option, value]  # fmt: skip
        assert main(argv) == 0
        msg = yaml.safe_load(out.read_text())
        ns = [p["time_from_start"]["sec"] * 10**9 + p["time_from_start"]["nanosec"]
              for p in msg["points"]]  # fmt: skip
        assert ns[0] == 0 and ns[-1] == 5 * 10**9 and 1_230_000_000 in ns
        assert count is None or len(ns) == count
        at = round(1.23 / 0.01)
        via = msg["points"][ns.index(1_230_000_000)]
        assert via["positions"] == res.q[at].tolist() and via["velocities"] == res.qd[at].tolist()
    rate = yaml.safe_load((tmp_path / "thin--rate.yaml").read_text())
    assert len(rate["points"]) == 18  # steps 0, 33, …, 495 (3 Hz on 0.01 s), the via, the end


def test_json_and_yaml_exports_hold_the_same_message(tmp_path):
    res = ap.plan(ap.paper_task("scara"), "ilwr-exact")
    a = json.loads(export.write_trajectory(res, tmp_path / "t.json", points=9).read_text())
    b = yaml.safe_load(export.write_trajectory(res, tmp_path / "t.yml", points=9).read_text())
    assert a == b and len(a["points"]) == 9
