"""Demonstrations as a user gives them: CSV files (header or not), arrays, on the task grid."""

import logging
import math

import numpy as np
import pytest

from alts_pin import TaskError, load_robot, paper_task, plan
from alts_pin.demo import Demonstration, fit_times, on_grid, read_csv

JOINTS = ("q1", "q2", "q3")


@pytest.fixture(scope="module")
def task():
    return paper_task(load_robot("scara"), via=1.5)


def _write(path, header, rows):
    lines = ([header] if header else []) + [",".join(f"{x:.17g}" for x in r) for r in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


def _cubic(t, goal, span):
    u = np.clip(t / span, 0, 1)
    return np.outer(3 * u**2 - 2 * u**3, goal)


def test_header_columns_are_matched_by_joint_name(tmp_path):
    t = np.linspace(0, 5, 11)
    q = np.column_stack([t, 2 * t, 3 * t])
    # The file names its columns in another order, with one extra column.
    p = _write(
        tmp_path / "d.csv", "time,q3,extra,q1,q2", np.column_stack([t, q[:, 2], -t, q[:, :2]])
    )
    demo = read_csv(p, joints=JOINTS)
    assert demo.columns == JOINTS and np.array_equal(demo.q, q) and np.array_equal(demo.t, t)
    t2, q2 = demo  # unpacks as the (t, q) pair the planner takes
    assert t2 is demo.t and q2 is demo.q
    with pytest.raises(TaskError, match=r"no column for joint q2: its header names q3, q1"):
        read_csv(_write(tmp_path / "e.csv", "t,q3,q1", np.column_stack([t, t, t])), joints=JOINTS)


def test_without_header_columns_follow_the_planned_joints(tmp_path):
    t = np.linspace(0, 5, 6)
    p = _write(tmp_path / "d.csv", None, np.column_stack([t, t, t, t]))
    demo = read_csv(p, joints=JOINTS)
    assert demo.columns is None and demo.q.shape == (6, 3)
    p = _write(tmp_path / "e.csv", None, np.column_stack([t, t]))
    with pytest.raises(TaskError, match=r"1 joint columns but the task plans 3 .*header naming"):
        read_csv(p, joints=JOINTS)


def test_a_numpy_commented_header_counts(tmp_path):
    t = np.linspace(0, 5, 6)
    p = tmp_path / "d.csv"
    np.savetxt(p, np.column_stack([t, t, 2 * t, 3 * t]), delimiter=",", header="t,q2,q3,q1")
    demo = read_csv(p, joints=JOINTS)
    assert demo.q[-1].tolist() == [15.0, 5.0, 10.0]


def test_the_csv_export_reads_back(tmp_path, task):
    res = plan(task, "ilwr-pi2", seed=0, updates=1)
    names = list(res.joint_names)
    header = ",".join(["t", *names, *(f"{n}.velocity" for n in names)])
    p = _write(tmp_path / "out.csv", header, np.column_stack([res.t, res.q, res.qd]))
    for demo in (read_csv(p), read_csv(p, joints=task.joints, duration=task.duration)):
        assert demo.columns == task.joints and demo.note == ""
        assert np.array_equal(demo.t, res.t) and np.array_equal(demo.q, res.q)
    again = plan(task, "ilwr-pi2", seed=0, updates=1, demo=read_csv(p))
    assert np.allclose(again.demo, res.q, atol=0)


def test_absolute_times_start_at_zero(tmp_path, task):
    t = 1.7e9 + np.linspace(0, 5, 101)
    q = _cubic(t - t[0], task.goal, 3.5)
    demo = read_csv(_write(tmp_path / "d.csv", "t,q1,q2,q3", np.column_stack([t, q])))
    assert demo.t[0] == 0.0 and demo.t[-1] == pytest.approx(5.0, abs=1e-6)
    assert "start at 1.7e+09 s: shifted" in demo.note
    res = plan(task, "ilwr-pi2", seed=0, updates=1, demo=demo)
    assert np.ptp(res.demo[:, :2], axis=0).min() > 0.5  # a motion, not flattened to a constant


def test_another_duration_is_time_scaled_or_refused(tmp_path, task):
    t = np.linspace(0, 10, 201)
    q = _cubic(t, task.goal, 7.0)
    p = _write(tmp_path / "d.csv", "t,q1,q2,q3", np.column_stack([t, q]))
    demo = read_csv(p, duration=5.0)
    assert demo.t[-1] == pytest.approx(5.0) and "of 10 s time-scaled by 0.5" in demo.note
    with pytest.raises(TaskError, match=r"lasts 10 s but the task 5 s"):
        read_csv(p, duration=5.0, exact_time=True)
    # Arrays straight to on_grid: the whole motion lands on the grid, not its first half.
    notes = []
    grid = np.linspace(0, 5, 501)
    on = on_grid(t, q, grid, 3, notes=notes)
    assert np.abs(on[:, -1] - task.goal).max() < 1e-12
    assert np.abs(on[:, 250] - q[100]).max() < 1e-12  # 5 s of the demonstration at 2.5 s
    assert len(notes) == 1 and "time-scaled by 0.5" in notes[0]
    with pytest.raises(TaskError, match="lasts 10 s"):
        on_grid(t, q, grid, 3, exact_time=True)


def test_on_grid_logs_its_note_when_not_collected(caplog):
    t = np.linspace(0, 2, 5)
    with caplog.at_level(logging.WARNING, logger="alts_pin.demo"):
        on_grid(t, np.column_stack([t]), np.linspace(0, 4, 9), 1)
    assert "time-scaled by 2" in caplog.text


def test_a_demonstration_on_the_grid_is_unchanged():
    grid = np.linspace(0, 5, 501)
    t = np.linspace(0, 5, 37)
    q = np.column_stack([np.sin(t), np.cos(t)])
    expected = np.stack([np.interp(grid, t, q[:, d]) for d in range(2)])
    assert np.array_equal(on_grid(t, q, grid, 2), expected)
    assert fit_times(t, 5.0) == (pytest.approx(t, abs=0), "")


@pytest.mark.parametrize(
    ("rows", "message"),
    [
        ([[0, 1], [math.nan, 2], [2, 3]], r"line 3: values must be finite"),
        ([[0, 1], [1, math.inf], [2, 3]], r"line 3: values must be finite"),
        ([[0, 1], [1, 2], [1, 3]], r"line 4: times must be strictly increasing \(1 s after 1 s\)"),
        ([[0, 1], [2, 2], [1, 3]], r"line 4: times must be strictly increasing"),
        ([[0, 1]], r"needs columns t, q1..qD and 2\+ rows"),
    ],
)
def test_bad_times_and_values_are_refused(tmp_path, rows, message):
    p = tmp_path / "bad.csv"
    p.write_text("t,q1\n" + "\n".join(",".join(str(x) for x in r) for r in rows) + "\n")
    with pytest.raises(TaskError, match=message):
        read_csv(p)


def test_malformed_files(tmp_path):
    with pytest.raises(TaskError, match=r"demonstration file not found: "):
        read_csv(tmp_path / "none.csv")
    p = tmp_path / "ragged.csv"
    p.write_text("t,q1\n0,1\n1,2,3\n")
    with pytest.raises(TaskError, match="line 3: 3 values, but the first row has 2"):
        read_csv(p)
    p.write_text("t,q1,q2\n0,1\n1,2\n")
    with pytest.raises(TaskError, match="header names 3 columns, the rows have 2"):
        read_csv(p)
    p.write_text("t,q1\n0,1\n1,abc\n")
    with pytest.raises(TaskError, match=r"line 3: expected numbers, got '1,abc'"):
        read_csv(p)
    with pytest.raises(TaskError, match="strictly increasing"):
        on_grid([0, 2, 1], np.zeros((3, 1)), np.linspace(0, 1, 3), 1)


def test_demonstration_is_a_pair():
    d = Demonstration([0, 1], [[0], [1]], ("q1",), "a note")
    t, q = d
    assert (
        t.tolist() == [0.0, 1.0]
        and len(d) == 2
        and d.columns == ("q1",)
        and d.note == "a note"
        and q.shape == (2, 1)
    )
