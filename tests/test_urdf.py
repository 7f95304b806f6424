"""load_robot: the known robots, foreign URDF files, package folders, load errors."""

import ast
from pathlib import Path

import numpy as np
import pytest

import alts_pin.robot as robot_mod
import alts_pin.urdf as urdf_mod
from alts_pin import RobotError, load_robot
from alts_pin.urdfgen import planar_urdf


@pytest.fixture(scope="module")
def robots():
    return {name: load_robot(name) for name in ("ur5", "scara", "planar10")}


def test_known_robots(robots):
    ur5, scara, planar = robots["ur5"], robots["scara"], robots["planar10"]
    assert (ur5.nq, ur5.frame) == (6, "tool0")
    assert ur5.joint_names[0] == "shoulder_pan_joint"
    assert (scara.nq, scara.frame, scara.joint_names) == (4, "ee", ("q1", "q2", "q3", "q4"))
    assert (planar.nq, planar.frame) == (10, "ee")
    assert planar.joint_names == tuple(f"q{k}" for k in range(1, 11))
    for r in robots.values():
        assert r.lower.shape == r.upper.shape == r.velocity_limit.shape == (r.nq,)
        assert np.all(r.lower < r.upper) and np.all(r.velocity_limit > 0)
        assert r.model.getFrameId(r.frame) == r.frame_id
    assert scara.revolute.tolist() == [True, True, True, False]
    assert (scara.lower[3], scara.upper[3]) == (-0.1, 0.1)


def test_name_is_case_insensitive():
    assert load_robot("SCARA").name == "scara"


def test_unknown_name_lists_known():
    with pytest.raises(RobotError, match=r"unknown robot 'ur6'.*ur5, scara, planar10"):
        load_robot("ur6")


def test_missing_file(tmp_path):
    with pytest.raises(RobotError, match="URDF file not found"):
        load_robot(tmp_path / "nope.urdf")
    with pytest.raises(RobotError, match="not a URDF file"):
        load_robot(tmp_path)


def test_malformed_xml(tmp_path, capfd):
    p = tmp_path / "bad.urdf"
    p.write_text('<robot name="x"><link name="a"')
    with pytest.raises(RobotError, match="not well-formed XML"):
        load_robot(p)
    p.write_text("<sdf/>")
    with pytest.raises(RobotError, match="root element is <sdf>"):
        load_robot(p)


def test_invalid_urdf_reason_and_no_c_stderr(tmp_path, capfd):
    p = tmp_path / "nolimits.urdf"
    p.write_text(
        '<robot name="x"><link name="a"/><link name="b"/>'
        '<joint name="j" type="revolute"><parent link="a"/><child link="b"/></joint></robot>'
    )
    with pytest.raises(RobotError, match="does not specify limits"):
        load_robot(p)
    assert capfd.readouterr().err == ""  # urdfdom's C-level messages were captured


def test_continuous_joint_rejected(tmp_path):
    p = tmp_path / "cont.urdf"
    p.write_text(
        '<robot name="c"><link name="a"/><link name="b"/>'
        '<joint name="j" type="continuous"><parent link="a"/><child link="b"/>'
        '<axis xyz="0 0 1"/></joint></robot>'
    )
    with pytest.raises(RobotError, match=r"nq = 2 but nv = 1.*continuous"):
        load_robot(p)


def test_unknown_frame_lists_frames():
    with pytest.raises(RobotError, match=r"no frame 'hand'.*ee, link4"):
        load_robot("scara", frame="hand")


def test_foreign_urdf_default_frame_and_package_dirs(tmp_path, robots):
    p = tmp_path / "arm" / "urdf" / "three.urdf"
    p.parent.mkdir(parents=True)
    p.write_text(planar_urdf(3, 0.2))
    r = load_robot(p, package_dirs=[tmp_path / "meshes"])
    assert (r.name, r.frame, r.nq) == ("planar3", "ee", 3)
    assert r.package_dirs[0] == str(tmp_path / "meshes")
    assert str(p.parent) in r.package_dirs and str(tmp_path / "arm") in r.package_dirs
    assert r.position(np.zeros(3)) == pytest.approx([0.6, 0, 0], abs=1e-12)
    # The UR5 file itself, loaded as a foreign URDF: the tip of its chain is tool0.
    assert load_robot(robots["ur5"].urdf_path).frame == "tool0"


def test_fallback_to_generator_text(monkeypatch, tmp_path, robots):
    monkeypatch.setattr(urdf_mod, "ROBOTS_DIR", tmp_path)  # robots/ not shipped
    r = load_robot("scara")
    assert r.urdf_path is None and r.urdf_xml is not None
    q = np.array([0.3, -0.2, 0.1, 0.05])
    assert r.position(q) == pytest.approx(robots["scara"].position(q), abs=1e-15)
    assert r.visual_model.ngeoms > 0


def test_robot_module_does_not_import_urdf():
    # urdf.py builds on robot.py; the reverse import would be a cycle.
    tree = ast.parse(Path(robot_mod.__file__).read_text(encoding="utf-8"))
    modules = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    assert not modules & {"urdf", "urdfgen"}
