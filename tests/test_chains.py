"""The right frame and chain (issue 19, item 4) on example-robot-data's robots, through the API and
the command line: the tool frame of the main chain (never a sensor), gripper joints that move
nothing but fingers, planned joints that move the frame, slow joints (a torso) held."""

import re

import numpy as np
import pytest
from _robots import erd_urdf_path

import alts_pin as ap
from alts_pin.chains import SLOW_FACTOR, frame_movers, held_notes
from alts_pin.cli import main
from alts_pin.description import describe


def _run(capfd, *argv):
    code = main([str(a) for a in argv])
    cap = capfd.readouterr()
    return code, cap.out, cap.err


@pytest.fixture(scope="module")
def erd():
    return {n: ap.load_robot(erd_urdf_path(n)) for n in ("baxter", "pr2", "so100", "so101")}


def test_the_paper_robots_keep_their_frames_and_chains():
    scara, planar, ur5 = (ap.load_robot(n) for n in ("scara", "planar10", "ur5"))
    assert (scara.frame, scara.default_joints) == ("ee", ("q1", "q2", "q3", "q4"))  # q4 0.5 m/s
    assert (planar.frame, planar.default_joints) == ("ee", tuple(f"q{k}" for k in range(1, 11)))
    assert (ur5.frame, ur5.default_joints) == ("tool0", ur5.joint_names)
    assert describe(ur5).turns_only == ("wrist_3_joint",)  # the flange roll: tool0 on its axis


def test_the_panda_default_plans(capfd):
    panda = ap.load_robot(erd_urdf_path("panda"))
    assert panda.frame == "panda_hand_tcp"
    assert panda.default_joints == tuple(f"panda_joint{k}" for k in range(1, 8))
    start, goal, via = [0.4, 0.2, 0.5], [0.3, -0.3, 0.4], [0.5, 0.0, 0.6]
    res = ap.plan(ap.make_task(panda, start, goal, [(2.0, via)]), "ilwr-exact")
    assert res.ok and res.errors.vias[0].cartesian_mm < 1.0 and res.errors.goal_mm < 1.0
    points = ["--start", "0.4,0.2,0.5", "--goal", "0.3,-0.3,0.4", "--via-point", "0.5,0,0.6"]
    argv = ["plan", "--urdf", erd_urdf_path("panda"), *points, "--via", "2"]
    code, out, err = _run(capfd, *argv, "--method", "ilwr-exact", "--strict")
    assert code == 0 and "warning" not in err and "planned joints: panda_joint1," in out
    assert "verdict: ok: 7 joints within position and velocity limits, every via passed" in out


def test_baxters_default_frame_is_its_gripper_not_its_range_sensor(erd, capfd):
    baxter = erd["baxter"]
    assert baxter.frame == "right_gripper"
    assert baxter.default_joints == tuple(
        f"right_{j}" for j in ("s0", "s1", "e0", "e1", "w0", "w1", "w2")
    )
    away = baxter.frame_placement("right_hand_range_link").translation - baxter.position(
        baxter.neutral()
    )
    assert np.linalg.norm(away) == pytest.approx(0.134, abs=0.001)  # what the old default was
    code, out, _ = _run(capfd, "robots", "--urdf", erd_urdf_path("baxter"))
    assert code == 0 and "default frame: right_gripper, the tool point on right_w2" in out
    passed = re.search(r"passed over as sensors: (.*)", out).group(1).split(", ")
    assert "right_hand_range_link" in passed and "right_hand_camera_link" in passed


@pytest.mark.parametrize("name", ["so100", "so101"])
def test_a_wrist_roll_that_turns_a_link_named_gripper_is_planned(erd, name):
    arm = erd[name]
    assert arm.default_joints[-1] == "wrist_roll" and len(arm.default_joints) == 5
    assert arm.frame == {"so100": "gripper", "so101": "gripper_frame_link"}[name]
    info = describe(arm)
    jaw = next(j for j in info.joints if j.name == "gripper")
    roll = next(j for j in info.joints if j.name == "wrist_roll")
    assert jaw.gripper and not roll.gripper  # the jaw is held, the roll is the arm's
    # SO-100's frame sits on the roll axis: the roll only turns it, and the description says so
    assert ("wrist_roll" in info.turns_only) == (name == "so100")


def test_a_wrist_roll_arm_plans_its_wrist_roll(erd, capfd):
    arm = erd["so101"]
    goal = np.array([0.5, 0.3, -0.3, 0.3, 1.0])
    turned = arm.full_configurations(arm.default_joints, goal)
    unturned = arm.full_configurations(arm.default_joints, [*goal[:4], 0.0])
    assert np.linalg.norm(arm.position(turned) - arm.position(unturned)) > 5e-3  # it moves it
    argv = ["plan", "--urdf", erd_urdf_path("so101"), "--start", "0,0,0,0,0", "--goal"]
    code, out, err = _run(capfd, *argv, "0.5,0.3,-0.3,0.3,1", "--method", "ilwr-exact", "--strict")
    assert code == 0 and "warning" not in err
    assert "planned joints: shoulder_pan, shoulder_lift, elbow_flex, wrist_flex, wrist_roll" in out
    assert "held joints: gripper = 0" in out
    # the old default frame (the wrist, on wrist_flex's axis) is still there when asked for
    wrist = ap.load_robot(erd_urdf_path("so101"), frame="wrist_link")
    assert wrist.default_joints == arm.default_joints[:4]


def test_pr2s_default_chain_holds_the_torso_and_says_how_to_plan_it(erd, capfd):
    pr2 = erd["pr2"]
    assert pr2.frame == "r_gripper_tool_frame" and "torso_lift_joint" not in pr2.default_joints
    assert pr2.default_joints[0] == "r_shoulder_pan_joint" and len(pr2.default_joints) == 7
    torso = pr2.velocity_limit[pr2.joint_indices(["torso_lift_joint"])[0]]
    arm = np.median(pr2.velocity_limit[pr2.joint_indices(pr2.default_joints)])
    assert torso == 0.013 and arm / torso > SLOW_FACTOR
    (note,) = held_notes(pr2, pr2.default_joints)
    assert note.startswith("torso_lift_joint is held: its velocity limit, 0.013 m/s, is ")
    code, out, _ = _run(capfd, "robots", "--urdf", erd_urdf_path("pr2"))
    assert code == 0 and f"  {note}" in out.splitlines()
    joints = re.search(r"--joints (\S+)", note).group(1)
    assert joints.split(",") == ["torso_lift_joint", *pr2.default_joints]
    # the default plan holds the torso; the line's --joints plans it
    base = ["plan", "--urdf", erd_urdf_path("pr2"), "--task-only", "--start"]
    code, out, _ = _run(capfd, *base, "0,0,0,-0.5,0,-0.5,0", "--goal", "0.3,0,0,-0.8,0,-0.4,0")
    assert code == 0 and "held joints: torso_lift_joint = 0, " in out
    assert "planned joints: r_shoulder_pan_joint," in out
    start, goal = "0.1,0,0,0,-0.5,0,-0.5,0", "0.2,0.3,0,0,-0.8,0,-0.4,0"
    code, out, _ = _run(capfd, *base, start, "--goal", goal, "--joints", joints)
    assert code == 0 and "planned joints: torso_lift_joint, r_shoulder_pan_joint" in out


def test_a_joint_that_cannot_move_the_frame_is_refused(erd, capfd):
    baxter = erd["baxter"]
    assert "head_pan" not in frame_movers(baxter) and "right_s0" in frame_movers(baxter)
    with pytest.raises(ap.TaskError, match=r"joint head_pan cannot move the frame right_gripper"):
        ap.make_task(baxter, [0.0, 0.0], [0.1, 0.1], joints=["head_pan", "right_s0"])
    with pytest.raises(ap.TaskError, match=r"joints left_s0, left_s1 cannot move the frame"):
        ap.Task(baxter, ("left_s0", "left_s1"), (0.0, 0.0), (0.1, 0.1))
    argv = ["plan", "--urdf", erd_urdf_path("so101"), "--start", "0,0", "--goal", "0.5,0.5"]
    code, _, err = _run(capfd, *argv, "--joints", "wrist_roll,gripper", "--task-only")
    assert code == 1 and err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith(
        "alts-pin: error: so101_new_calib: joint gripper cannot move the frame gripper_frame_link "
        "(it is not on the chain from the base to it: shoulder_pan, shoulder_lift, elbow_flex, "
        "wrist_flex, wrist_roll); plan joints of that chain, or choose a frame it moves"
    )


def test_a_master_moves_the_frame_its_mimic_joint_carries():
    panda = ap.load_robot(erd_urdf_path("panda"), frame="panda_rightfinger")
    assert "panda_finger_joint1" in frame_movers(panda)  # through finger 2, which mimics it
    task = ap.make_task(panda, [0.0], [0.03], joints=["panda_finger_joint1"])
    assert task.joints == ("panda_finger_joint1",)


GRIPPER_ARM = """<robot name="roll">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="{roll_link}"/>
  <link name="{jaw_link}"/><link name="cam"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="1" velocity="2"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.3 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="1" velocity="2"/></joint>
  <joint name="roll" type="revolute"><parent link="l2"/><child link="{roll_link}"/>
    <origin xyz="0.3 0 0"/><axis xyz="1 0 0"/><limit lower="-2" upper="2" effort="1"
    velocity="2"/></joint>
  <joint name="{jaw_joint}" type="revolute"><parent link="{roll_link}"/>
    <child link="{jaw_link}"/><origin xyz="0.1 0.02 0"/><axis xyz="0 0 1"/>
    <limit lower="0" upper="1" effort="1" velocity="2"/></joint>
  <joint name="cam_mount" type="fixed"><parent link="{roll_link}"/><child link="cam"/>
    <origin xyz="0.05 0 0.05"/></joint>
</robot>
"""


@pytest.mark.parametrize(
    ("roll_link", "jaw_joint", "jaw_link", "frame", "held"),
    [
        ("gripper_link", "jaw_joint", "jaw", "gripper_link", True),  # SO-100's case
        ("gripper_body", "gripper", "gripper_mover", "gripper_body", True),  # Z1's jaw
        ("gripper_link", "gripper", "gripper_tcp", "gripper_tcp", False),  # carries the tool
    ],
)
def test_a_gripper_joint_moves_nothing_but_finger_and_jaw_links(
    tmp_path, roll_link, jaw_joint, jaw_link, frame, held
):
    path = tmp_path / "roll.urdf"
    path.write_text(GRIPPER_ARM.format(roll_link=roll_link, jaw_joint=jaw_joint, jaw_link=jaw_link))
    r = ap.load_robot(path)
    assert r.default_joints == ("j1", "j2", "roll", *(() if held else (jaw_joint,)))
    assert r.frame == frame  # never the camera link on the roll
