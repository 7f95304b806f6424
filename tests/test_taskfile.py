"""Task files: `plan --task-file` (TOML), the task a result records, a rerun from it, the
command line over the file, and bad files said in one line naming the key."""

from __future__ import annotations

import json

import numpy as np
import pytest

from alts_pin.cli import main
from alts_pin.errors import TaskError
from alts_pin.taskfile import read_task_file

UR5 = """
robot = "ur5"
duration = 3.0
dt = 0.01
start = [0.0, -1.2, 1.2, -1.5, -1.5, 0.0]
goal = [0.8, -1.0, 1.0, -1.6, -1.5, 0.4]
space = "task"

[[via]]
t = 1.2
point = [0.3, 0.35, 0.45]

[cost]
acceleration = 1.0

[planner]
method = "ilwr-exact"
seed = 3
"""


def _write(folder, text, name="task.toml"):
    path = folder / name
    path.write_text(text)
    return path


def _plan(capsys, *argv) -> tuple[int, str, str]:
    code = main(["plan", *map(str, argv)])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_a_task_file_round_trips_through_its_result(tmp_path, capsys):
    path = _write(tmp_path, UR5)
    first = tmp_path / "r.json"
    code, out, _ = _plan(capsys, "--task-file", path, "--json", first)
    assert code == 0, out
    assert "(task space):" in out  # the landmark judged by FK, in mm
    rec = json.loads(first.read_text())
    assert rec["method"] == "ilwr-exact" and rec["seed"] == 3
    assert rec["task"]["via"][0]["space"] == "task"
    assert rec["task"]["planner"]["method"] == "ilwr-exact"
    assert main(["show", str(first)]) == 0
    shown = capsys.readouterr().out
    assert "(task space):" in shown
    again = tmp_path / "again.json"
    code, _, _ = _plan(capsys, "--task-file", first, "--json", again)
    assert code == 0
    rerun = json.loads(again.read_text())
    assert rerun["q"] == rec["q"]  # bitwise: the same task, method, seed and options
    assert rerun["task"] == rec["task"]
    err = rec["errors"]["vias"][0]
    assert err["cartesian_mm"] < 1.0


def test_the_command_line_overrides_the_file(tmp_path, capsys):
    path = _write(tmp_path, UR5)
    out_json = tmp_path / "r.json"
    code, _, _ = _plan(
        capsys, "--task-file", path, "--seed", "5", "--duration", "3.5", "--space", "joint",
        "--set", "basis=12", "--json", out_json,
    )  # fmt: skip
    assert code == 0
    rec = json.loads(out_json.read_text())
    assert rec["seed"] == 5 and rec["duration"] == 3.5
    assert rec["config"]["basis"] == 12
    assert rec["config"]["weight_acceleration"] == 1.0  # the file's [cost] kept
    assert [v["space"] for v in rec["vias"]] == ["joint"]


def test_a_file_via_weight_and_q_are_kept(tmp_path):
    text = UR5.replace("point = [0.3, 0.35, 0.45]", "point = [0.3, 0.35, 0.45]\nweight = 2e5")
    task = read_task_file(_write(tmp_path, text)).task()
    (via,) = task.vias
    assert via.weight == 2e5 and via.space == "task"
    fk = task.robot.position(task.full_q(via.q))
    np.testing.assert_allclose(fk, [0.3, 0.35, 0.45], atol=1e-6)  # its IK reaches the point


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (("duration = 3.0", "duraton = 3.0"), "unknown key 'duraton'"),
        (("t = 1.2", "t = 1.2\ntime = 2"), "unknown key 'via[0].time'"),
        (('method = "ilwr-exact"', 'method = "ilwr-exact"\nupdate = 4'), "planner.update"),
        (("dt = 0.01", 'dt = "fast"'), "dt: expected a whole number or a number"),
        (("t = 1.2", "t = 3.5"), "via[0].t: 3.5 s is outside the duration (0, 3) s"),
        (("acceleration = 1.0", "acceleraton = 1.0"), "unknown key 'cost.acceleraton'"),
        (("seed = 3", "seed = 3\noptions = { basiss = 4 }"), "unknown option 'basiss'"),
        (('space = "task"', 'space = "cartesian"'), "space: expected joint or task"),
        (("[[via]]", "[[via]\n"), "not TOML"),
    ],
)
def test_a_bad_task_file_is_one_line_naming_the_key(tmp_path, capsys, change, message):
    path = _write(tmp_path, UR5.replace(*change))
    out_json = tmp_path / "r.json"
    code, _, err = _plan(capsys, "--task-file", path, "--json", out_json)
    lines = err.strip().splitlines()
    assert code == 1 and len(lines) == 1, err
    assert message in lines[0] and str(path) in lines[0], lines[0]
    assert not out_json.exists()  # no partial file


def test_a_result_without_a_recorded_task_is_refused(tmp_path):
    path = _write(tmp_path, json.dumps({"q": []}), "old.json")
    with pytest.raises(TaskError, match="without a recorded task"):
        read_task_file(path)


def test_a_urdf_path_in_a_task_file_is_relative_to_the_file(tmp_path, capsys):
    from alts_pin.urdfgen import GENERATORS

    (tmp_path / "robots").mkdir()
    (tmp_path / "robots" / "arm.urdf").write_text(GENERATORS["scara"]())
    text = """
robot = "robots/arm.urdf"
start = [0.0, 0.0, 0.0, 0.0]
goal = [0.5, 0.4, 0.02, 0.1]
[[via]]
t = 1.5
q = [0.2, 0.3, 0.01, 0.05]
[planner]
method = "ilwr-exact"
"""
    path = _write(tmp_path / "robots", text)  # the file beside a folder of the same name
    (tmp_path / "robots" / "robots").mkdir()
    (tmp_path / "robots" / "robots" / "arm.urdf").write_text(GENERATORS["scara"]())
    code, out, err = _plan(capsys, "--task-file", path)
    assert code == 0, err
    assert "via at 1.50 s:" in out


def test_the_command_line_plans_a_pose_in_task_space(capsys):
    from _robots import erd_urdf_path

    code, out, err = _plan(
        capsys, "--urdf", erd_urdf_path("panda"), "--start", "0,-0.3,0,-2.2,0,2,0.8",
        "--goal", "0.8,0.2,0.3,-1.6,0.2,1.8,1.2", "--via", "1.5",
        "--via-point", "0.45,0.25,0.45,3.1,0.1,0.3", "--space", "task", "--method", "ilwr-exact",
    )  # fmt: skip
    assert code == 0, err
    line = next(x for x in out.splitlines() if x.startswith("via at 1.50 s (task space)"))
    mm, deg = (float(x.strip().rstrip("°").split()[0]) for x in line.split(":")[1].split(","))
    assert mm <= 1.0 and deg <= 1.0, line
    assert "a local optimum of its basis (Gauss–Newton" in out
    assert "its landmarks left out" in out


def test_the_task_file_of_the_docs_plans(tmp_path, capsys):
    from pathlib import Path

    docs = (Path(__file__).parents[1] / "docs" / "robots.md").read_text()
    text = docs.split("```toml\n", 1)[1].split("```", 1)[0]
    code, out, err = _plan(capsys, "--task-file", _write(tmp_path, text), "--seed", "0")
    assert code == 0, err
    line = next(x for x in out.splitlines() if x.startswith("via at 1.20 s (task space)"))
    assert float(line.split(":")[1].split()[0]) < 1.0, line  # mm, by FK
    assert "ilwr-exact, seed 0" in out  # the file's method, the command line's seed
