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
    with pytest.raises(RobotError, match="is a folder, not a regular file"):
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


def test_continuous_joint_is_an_angle(tmp_path):
    p = tmp_path / "cont.urdf"
    p.write_text(
        '<robot name="c"><link name="a"/><link name="b"/>'
        '<joint name="j" type="continuous"><parent link="a"/><child link="b"/>'
        '<axis xyz="0 0 1"/></joint></robot>'
    )
    r = load_robot(p)
    assert (r.nq, r.model.nq, r.joint_names) == (1, 2, ("j",))
    assert r.continuous.tolist() == [True] and (r.lower[0], r.upper[0]) == (-np.inf, np.inf)
    assert r.model_q([0.5]) == pytest.approx([np.cos(0.5), np.sin(0.5)])


def test_unsupported_joint_is_named(tmp_path):
    p = tmp_path / "float.urdf"
    p.write_text(
        '<robot name="f"><link name="a"/><link name="b"/><link name="c"/>'
        '<joint name="free" type="floating"><parent link="a"/><child link="b"/></joint>'
        '<joint name="j" type="continuous"><parent link="b"/><child link="c"/></joint></robot>'
    )
    with pytest.raises(RobotError, match=r"joint free \(JointModelFreeFlyer\) not supported"):
        load_robot(p)


def test_builtin_only_by_name(tmp_path, robots):
    assert [robots[n].builtin for n in ("ur5", "scara", "planar10")] == ["ur5", "scara", "planar10"]
    p = tmp_path / "mine.urdf"
    p.write_text(planar_urdf(3, 0.2).replace('name="planar3"', 'name="scara"', 1))
    mine = load_robot(p)
    assert (mine.name, mine.builtin) == ("scara", None)
    assert load_robot(robots["ur5"].urdf_path).builtin is None  # the same file, given by path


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


# ---- the main chain, its tool frame and the planned joints (alts_pin/chains.py) ----------
def _gripper_arm(tips, fingers=True, head=True):
    """A 3-joint arm with fixed links `tips` on its last joint, two fingers, a head branch."""

    def revolute(name, parent, child, x=0.2, kind="revolute", mimic=""):
        limit = '<limit lower="-2" upper="2" effort="1" velocity="1"/>'
        if kind == "prismatic":
            limit = '<limit lower="0" upper="0.04" effort="1" velocity="0.1"/>'
        return (
            f'<joint name="{name}" type="{kind}"><parent link="{parent}"/>'
            f'<child link="{child}"/><origin xyz="{x} 0 0"/><axis xyz="0 0 1"/>{limit}'
            f"{mimic}</joint>"
        )

    links = ["base", "l1", "l2", "l3", *tips]
    parts = [
        revolute("j1", "base", "l1", 0),
        revolute("j2", "l1", "l2"),
        revolute("j3", "l2", "l3"),
    ]
    parts += [
        f'<joint name="{t}_joint" type="fixed"><parent link="l3"/><child link="{t}"/>'
        '<origin xyz="0.05 0 0"/></joint>'
        for t in tips
    ]
    if fingers:
        links += ["left_finger", "right_finger"]
        parts.append(revolute("finger_joint1", "l3", "left_finger", 0.1, "prismatic"))
        mimic = '<mimic joint="finger_joint1"/>'
        parts.append(revolute("finger_joint2", "l3", "right_finger", 0.1, "prismatic", mimic))
    if head:
        links += ["neck"]
        parts.append(revolute("head_joint", "base", "neck", 0))
    body = "".join(f'<link name="{n}"/>' for n in links) + "".join(parts)
    return f'<robot name="gripper_arm">{body}</robot>'


@pytest.mark.parametrize(
    ("tips", "frame"),
    [
        (["flange", "camera_link", "tool_tcp"], "tool_tcp"),
        (["ee_link", "tool0"], "tool0"),  # tool before ee
        (["flange", "camera_link"], "flange"),
        (["camera_link", "marker"], "marker"),  # no tool name: the last link on the chain
        (["finger_pad"], "l3"),  # a finger's link is never the tool
    ],
)
def test_default_frame_is_the_tool_of_the_main_chain(tmp_path, tips, frame):
    p = tmp_path / "arm.urdf"
    p.write_text(_gripper_arm(tips))
    r = load_robot(p)
    assert r.frame == frame
    assert r.default_joints == ("j1", "j2", "j3")  # fingers, mimic and the head branch held
    assert set(r.joint_names) == {"j1", "j2", "j3", "finger_joint1", "finger_joint2", "head_joint"}


def test_describe_lists_chains_frames_and_defaults(tmp_path):
    from alts_pin.chains import describe, format_description

    p = tmp_path / "arm.urdf"
    p.write_text(_gripper_arm(["flange", "tool0"]))
    info = describe(load_robot(p, frame="flange"))
    assert (info.frame, info.default_frame) == ("flange", "tool0")
    assert info.default_joints == ("j1", "j2", "j3") and info.builtin is None
    assert dict(info.held) == {"finger_joint1": 0.0, "finger_joint2": 0.0, "head_joint": 0.0}
    main, *others = info.chains
    assert main.main and main.joints == ("j1", "j2", "j3")
    assert {(c.branch, c.joints[-1]) for c in others} == {
        ("j3", "finger_joint1"),
        ("j3", "finger_joint2"),
        (None, "head_joint"),
    }
    joints = {j.name: j for j in info.joints}
    assert joints["finger_joint2"].mimic.master == "finger_joint1"
    assert joints["finger_joint1"].gripper and not joints["j3"].gripper
    assert joints["finger_joint1"].kind == "prismatic" and joints["j1"].kind == "revolute"
    text = format_description(info)
    assert "default frame: tool0 (loaded with frame flange)" in text
    assert "planned joints by default (3): j1, j2, j3" in text
    assert "finger_joint2 = 0 (follows finger_joint1)" in text
    assert "  j3: l3, flange, tool0" in text and "after j3: finger_joint1" in text


def test_describe_names_frames_sharing_a_name(tmp_path):
    from alts_pin.chains import describe, format_description

    p = tmp_path / "arm.urdf"
    xml = _gripper_arm(["grip"], fingers=False, head=False).replace('"grip_joint"', '"grip"')
    p.write_text(xml)
    r = load_robot(p, frame="grip")
    assert r.model.frames[r.frame_id].type.name == "BODY"
    info = describe(r)
    assert info.shared_names == (("grip", ("fixed joint", "link")),)
    assert "'grip' is shared by a fixed joint and a link: it means the link" in (
        format_description(info)
    )
