"""Exports: CSV columns with joint names, ROS JointTrajectory as JSON and YAML."""

import json

import numpy as np
import pytest

import alts_pin as ap
from alts_pin.export import joint_trajectory, write_csv, write_trajectory


@pytest.fixture(scope="module")
def result():
    return ap.plan(ap.paper_task("scara", via=1.5), "ilwr-pi2", seed=0, updates=20)


def test_csv_has_named_columns_and_the_plan_to_the_last_digit(result, tmp_path):
    path = write_csv(result, tmp_path / "plan.csv")
    lines = path.read_text().splitlines()
    assert lines[0].split(",") == [
        "t", "q1", "q2", "q3", "q1.velocity", "q2.velocity", "q3.velocity",
        "q1.acceleration", "q2.acceleration", "q3.acceleration",
    ]  # fmt: skip
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    assert data.shape == (len(result.t), 10)
    np.testing.assert_array_equal(data[:, 0], result.t)
    np.testing.assert_array_equal(data[:, 1:4], result.q)  # repr: exact round trip
    np.testing.assert_array_equal(data[:, 7:], result.qdd)


def test_joint_trajectory_json_and_yaml_hold_the_same_message(result, tmp_path):
    msg = joint_trajectory(result)
    assert msg["joint_names"] == ["q1", "q2", "q3"] and len(msg["points"]) == len(result.t)
    p = msg["points"][150]
    assert p["time_from_start"] == {"sec": 1, "nanosec": 500_000_000}
    assert p["positions"] == result.q[150].tolist() and p["velocities"] == result.qd[150].tolist()
    assert json.loads(write_trajectory(result, tmp_path / "t.json").read_text()) == msg
    yaml = pytest.importorskip("yaml", reason="PyYAML not installed: YAML checked as text only")
    assert yaml.safe_load(write_trajectory(result, tmp_path / "t.yaml").read_text()) == msg
