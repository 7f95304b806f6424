"""The meshcat face: animation, standalone HTML, live viewer, `show` / `--html` / `--view`."""

from __future__ import annotations

import dataclasses
import json
import os
import re
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from _viewing import owned_pids, page_commands, tokened_env, wait_gone

import alts_pin
from alts_pin import viz
from alts_pin.cli import main
from alts_pin.errors import AltsPinError, RobotError
from alts_pin.planner import plan
from alts_pin.result import Result

ROBOTS = ("ur5", "scara", "planar10")
FAST = {"updates": 30}  # the viewer needs a trajectory, not a good one


@pytest.fixture(scope="module")
def results() -> dict[str, Result]:
    out = {}
    for name in ROBOTS:
        task = alts_pin.paper_task(alts_pin.load_robot(name))
        out[name] = plan(task, "alts", seed=0, **FAST)
    return out


@pytest.fixture
def token(monkeypatch):
    with tokened_env(monkeypatch) as t:
        yield t


def _by_type(commands: list[dict], kind: str) -> list[dict]:
    return [c for c in commands if c["type"] == kind]


@pytest.mark.parametrize("name", ROBOTS)
def test_page_holds_robot_geometry_markers_and_animation(results, name):
    result = results[name]
    scene = viz.animate(result)
    page = scene.static_html()
    assert "<script src" not in page  # meshcat's JavaScript is inlined: opens offline
    assert "MeshCat.Viewer" in page
    cmds = page_commands(page)

    objects = {c["path"] for c in _by_type(cmds, "set_object")}
    visuals = [g.name for g in scene.visualizer.visual_model.geometryObjects]
    assert visuals
    for g in visuals:
        assert f"/meshcat/robot/visuals/{g}" in objects
    assert {"/meshcat/markers/start", "/meshcat/markers/goal", "/meshcat/ee_path"} <= objects
    assert {f"/meshcat/markers/via_{k}" for k in range(1, len(result.vias) + 1)} <= objects
    # The landmark sphere sits at the via point's position.
    via = next(c for c in _by_type(cmds, "set_transform") if c["path"] == "/meshcat/markers/via_1")
    where = np.asarray(via["matrix"], float).reshape(4, 4, order="F")[:3, 3]
    first = result.vias[0]
    expected = (
        first.position
        if first.position is not None
        else scene.robot.position(viz.full_configurations(scene.robot, result.joint_names, first.q))
    )
    np.testing.assert_allclose(where, expected, atol=1e-6)

    (anim,) = _by_type(cmds, "set_animation")
    clips = {a["path"]: a["clip"] for a in anim["animations"]}
    assert set(clips) == {f"/meshcat/robot/visuals/{g}" for g in visuals}
    clip = next(iter(clips.values()))
    # Real timing: 25 frames per second of the 100 Hz grid, the last key at the duration.
    assert clip["fps"] == pytest.approx(25.0)
    times = [k["time"] for k in clip["tracks"][0]["keys"]]
    assert times[0] == 0 and times[-1] / clip["fps"] == pytest.approx(result.duration)
    assert len(times) == scene.frames == 126
    # The robot moves: some geometry is elsewhere at the end than at the start.
    moved = 0.0
    for c in clips.values():
        pos = next(t for t in c["tracks"] if t["name"] == ".position")["keys"]
        moved = max(moved, float(np.linalg.norm(np.subtract(pos[-1]["value"], pos[0]["value"]))))
    assert moved > 0.05


def test_animation_keys_follow_the_forward_kinematics(results):
    """The end-effector link's key frames are where FK puts it at those times."""
    result = results["scara"]
    scene = viz.animate(result)
    robot = scene.robot
    geom = scene.visualizer.visual_model
    k = max(range(len(geom.geometryObjects)), key=lambda i: geom.geometryObjects[i].parentJoint)
    g = geom.geometryObjects[k]
    (anim,) = _by_type(page_commands(scene.static_html()), "set_animation")
    clip = next(a["clip"] for a in anim["animations"] if a["path"].endswith(f"/{g.name}"))
    keys = next(t for t in clip["tracks"] if t["name"] == ".position")["keys"]
    Q = viz.full_configurations(robot, result.joint_names, result.q)
    data = robot.model.createData()
    for key in (keys[0], keys[len(keys) // 2], keys[-1]):
        i = round(key["time"] / clip["fps"] / result.dt)
        pin.forwardKinematics(robot.model, data, Q[i])
        M = data.oMi[g.parentJoint] * g.placement
        np.testing.assert_allclose(key["value"], M.translation, atol=1e-6)


def test_full_configurations_hold_unplanned_joints():
    scara = alts_pin.load_robot("scara")
    q = viz.full_configurations(scara, ["q3", "q1"], [[0.3, 0.1], [0.4, 0.2]])
    np.testing.assert_allclose(q, [[0.1, 0.0, 0.3, 0.0], [0.2, 0.0, 0.4, 0.0]])
    held = viz.full_configurations(scara, ["q1"], [0.5], q_fixed=[0, 0.2, 0.1, 0.01])
    np.testing.assert_allclose(held, [0.5, 0.2, 0.1, 0.01])
    with pytest.raises(AltsPinError, match=r"expected 2 planned joint values \(q1, q2\)"):
        viz.full_configurations(scara, ["q1", "q2"], [0.1, 0.2, 0.3])
    # One implementation: the viewer's is the robot's, which tasks use too.
    task = alts_pin.make_task(scara, [0.3, 0.1], [0.4, 0.2], joints=["q3", "q1"])
    np.testing.assert_array_equal(task.q_fixed, scara.default_q_fixed())
    np.testing.assert_array_equal(task.full_q([[0.3, 0.1], [0.4, 0.2]]), q)


def test_inline_display_survives_without_a_server(results):
    scene = viz.animate(results["scara"])
    cell = scene._repr_html_()
    assert cell.startswith("<div") and '<iframe srcdoc="' in cell
    assert "&lt;script&gt;" in cell and "<script>" not in cell  # escaped into the attribute
    assert "iframe src=" not in cell


def test_page_options_are_checked(results):
    scene = viz.animate(results["scara"])
    assert 'opts = {t: 2.5, hide: ["robot", "grid"]}' in scene.static_html(2.5, ["robot", "grid"])
    with pytest.raises(AltsPinError, match="cannot hide"):
        scene.static_html(hide=["nothing"])
    with pytest.raises(AltsPinError, match="finite"):
        scene.static_html(time=float("nan"))


def test_garbled_result_is_refused(results):
    # Built directly, not read from a file (reading checks the shapes itself).
    bad = dataclasses.replace(results["scara"], q=np.asarray(results["scara"].q)[:, :2])
    with pytest.raises(AltsPinError, match=r"q has shape \(501, 2\)"):
        viz.animate(bad)


def test_any_urdf_with_package_meshes_and_one_without_visuals(tmp_path):
    # ur10 from example-robot-data, loaded by path: its package:// meshes are found above it.
    from example_robot_data.robots_loader import ROBOTS as LOADERS
    from example_robot_data.utils import getModelPath

    loader = LOADERS["ur10"]
    sub = os.path.join(loader.path, loader.urdf_subpath, loader.urdf_filename)
    ur10 = alts_pin.load_robot(os.path.normpath(os.path.join(getModelPath(sub), sub)))
    q0 = np.array([0.0, -1.2, 1.2, -1.5, -1.5, 0.0])
    task = alts_pin.make_task(
        ur10, q0, q0 + 0.4, [(1.5, ur10.position(q0 + np.array([0.3, 0, 0.2, 0, 0, 0])))]
    )
    result = plan(task, seed=0, **FAST)
    scene = viz.animate(result)  # robot from result.urdf
    assert len(scene.visualizer.visual_model.geometryObjects) == 7
    assert scene.write_html(tmp_path / "ur10.html").stat().st_size > 1e6

    # A URDF without any <visual>: drawn as a stick figure.
    text = Path(alts_pin.urdf.ROBOTS_DIR, "scara.urdf").read_text()
    bare = tmp_path / "bare_arm.urdf"
    bare.write_text(re.sub(r"<visual>.*?</visual>", "", text, flags=re.S))
    robot = alts_pin.load_robot(bare)
    task = alts_pin.make_task(robot, [0, 0, 0, 0], [0.5, 0.5, 0.5, 0], [(1.5, [0.1, 0.6, 0.2, 0])])
    scene = viz.animate(plan(task, seed=0, **FAST))
    names = [g.name for g in scene.visualizer.visual_model.geometryObjects]
    assert "joint_1" in names and "link_2" in names


def test_missing_meshes_say_what_to_give(tmp_path):
    text = Path(alts_pin.urdf.ROBOTS_DIR, "scara.urdf").read_text()
    path = tmp_path / "lost.urdf"
    mesh = '<mesh filename="package://nowhere/meshes/x.stl"/>'
    path.write_text(re.sub(r"<geometry>.*?</geometry>", f"<geometry>{mesh}</geometry>", text))
    robot = alts_pin.load_robot(path)
    task = alts_pin.make_task(robot, [0, 0, 0, 0], [0.5, 0.5, 0.5, 0])
    with pytest.raises(RobotError, match="package-dir"):
        viz.animate(plan(task, seed=0, **FAST))


# ---- live viewer -------------------------------------------------------------------------
def test_live_viewer_receives_the_scene_and_stops(results, token):
    with viz.live_viewer() as live:
        pid = live.pid
        assert owned_pids(token, "meshcat.servers.zmqserver") == [pid]
        scene = viz.animate(results["scara"], viewer=live.viewer)
        page = urllib.request.urlopen(live.url, timeout=10).read().decode()
        assert "MeshCat" in page
        # The server holds the same scene as the in-memory recorder.
        served = live.viewer.static_html()
        assert served.count('fetch("data:') == len(scene._recorder.commands())
    assert wait_gone(pid)


def test_live_viewer_stops_on_errors(token):
    with pytest.raises(RuntimeError, match="boom"), viz.live_viewer() as live:
        pid = live.pid
        raise RuntimeError("boom")
    assert wait_gone(pid)


# ---- command line ------------------------------------------------------------------------
def test_plan_html_and_show(tmp_path, capsys):
    out, js = tmp_path / "scara.html", tmp_path / "scara.json"
    argv = ["plan", "--urdf", "scara", "--via", "1.5", "--updates", "30"]
    assert main([*argv, "--json", str(js), "--html", str(out)]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    assert "/meshcat/robot/visuals/" in json.dumps(
        [c["path"] for c in page_commands(out.read_text())]
    )

    again = tmp_path / "again.html"
    assert main(["show", str(js), "--html", str(again)]) == 0
    text = capsys.readouterr().out
    assert "alts, seed 0: 30 updates" in text and f"wrote {again}" in text

    def paths(page: str) -> list[tuple[str, str]]:
        return sorted((c["type"], c["path"]) for c in page_commands(page))

    assert paths(again.read_text()) == paths(out.read_text())

    assert main(["show", str(js)]) == 0
    assert "--html PATH" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (None, "result file not found"),
        ('{"robot": "scara",', "bad JSON"),
        ('{"robot": "scara"}', "lacks 'frame', 'joint_names'"),
        ("[1, 2]", "must be a JSON object"),
    ],
)
def test_show_refuses_missing_or_garbled_files(tmp_path, capsys, content, message):
    path = tmp_path / "r.json"
    if content is not None:
        path.write_text(content)
    assert main(["show", str(path), "--html", str(tmp_path / "x.html")]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("alts-pin: error: ") and message in err
    assert not (tmp_path / "x.html").exists()


def test_show_refuses_a_result_with_wrong_shapes(results, tmp_path, capsys):
    d = results["scara"].to_dict()
    d["q"] = d["q"][:10]
    path = tmp_path / "short.json"
    path.write_text(json.dumps(d))
    assert main(["show", str(path), "--html", str(tmp_path / "x.html")]) == 1
    err = capsys.readouterr().err
    assert "q must have shape" in err and "(10, 3)" in err


def _start_view(tmp_path: Path, results) -> tuple[subprocess.Popen, str, int]:
    js = results["scara"].to_json(tmp_path / "scara.json")
    proc = subprocess.Popen(
        [sys.executable, "-m", "alts_pin", "show", str(js), "--view"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    deadline = time.monotonic() + 60
    for line in proc.stdout:
        m = re.match(r"meshcat viewer: (\S+) \(server pid (\d+)\)", line)
        if m:
            return proc, m.group(1), int(m.group(2))
        if time.monotonic() > deadline:
            break
    proc.kill()
    raise AssertionError(f"no viewer URL; stderr: {proc.stderr.read()}")


def test_view_serves_until_ctrl_c(results, tmp_path, token):
    proc, url, server = _start_view(tmp_path, results)
    try:
        assert "MeshCat" in urllib.request.urlopen(url, timeout=10).read().decode()
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)
        assert proc.returncode == 0, err
        assert "stopped the meshcat viewer" in out
        assert wait_gone(server)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def test_view_server_dies_with_a_killed_command(results, tmp_path, token):
    # SIGKILL runs no cleanup: the server goes because it asked the kernel (PR_SET_PDEATHSIG).
    proc, _, server = _start_view(tmp_path, results)
    try:
        proc.kill()
        proc.wait(10)
        assert wait_gone(server, 10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_the_viewer_is_an_optional_face():
    """The core, the planner and the command line (until asked to show) never load meshcat."""
    code = (
        "import sys, alts_pin, alts_pin.planner, alts_pin.cli\n"
        "print(sorted(m for m in sys.modules if m.startswith(('meshcat', 'alts_pin.viz'))))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
