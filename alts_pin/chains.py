"""The kinematic tree of a robot: frames by name, its chains, the default end-effector frame and
planned joints, and which joints can move a frame (`description.py` puts it in words).

A gripper joint moves nothing but finger and jaw links (by their names, or any link of a joint
named like a gripper, tool points excepted). The main chain is the one with the most movable
joints (mimic joints not counted) that passes no gripper joint; ties go to the last in
Pinocchio's depth-first order. The default frame is a link on the main chain's last joint,
named like a tool point if one is (tcp, tool, ee, gripper, flange, hand, in this order of
preference), finger, jaw and sensor links (camera, range, imu, laser, ...) excepted; the
default planned joints are the movable joints from the base to the frame, mimic joints and
joints far slower than the rest of the chain (a torso) excepted.
"""

from __future__ import annotations

import math
import re
import statistics
from collections.abc import Collection
from dataclasses import dataclass
from typing import TYPE_CHECKING

import pinocchio as pin

from .errors import RobotError, TaskError

if TYPE_CHECKING:  # robot.py imports this module: the types only, no import cycle
    from .robot import Robot

__all__ = [
    "SLOW_FACTOR",
    "SlowJoint",
    "check_moves_frame",
    "default_frame",
    "frame_id_of",
    "frame_kind",
    "frame_movers",
    "held_notes",
    "planned_joints",
    "slow_joints",
]

# Words of a hand's or gripper's joints and links (names split at _, digits and camelCase).
_FINGER_WORDS = frozenset(
    "finger fingers fingertip thumb index middle ring little pinky mrl knuckle jaw claw phalanx"
    .split()
)  # fmt: skip
# A joint named "gripper" moves a jaw; a link named so is the tool's body, a fine frame.
_GRIPPER_JOINT_WORDS = _FINGER_WORDS | {"gripper"}
# Links that carry a sensor, never the default frame where another link is on the chain's end.
_SENSOR_WORDS = frozenset(
    "sensor range sonar camera cam imu accelerometer gyro laser lidar optical depth stereo rgb "
    "kinect xtion realsense".split()
)
# Tool-point names, most preferred first.
_PREFERRED = (
    frozenset({"tcp"}),
    frozenset({"tool"}),
    frozenset({"ee", "eef", "effector", "endeffector"}),
    frozenset({"gripper"}),
    frozenset({"flange"}),
    frozenset({"hand"}),
)
# A link named so is a tool point, never a gripper's moving part.
_TOOL_WORDS = frozenset().union(*_PREFERRED[:3], _PREFERRED[4])
#: A joint whose velocity limit is this many times below the median of its chain's (a torso
#: among arm joints) is held by default.
SLOW_FACTOR = 10.0


def words(name: str) -> set[str]:
    """The lower-case words of a name: `panda_hand_tcp` → hand, panda, tcp; `tool0` → tool."""
    return {w.lower() for w in re.findall(r"[A-Z]+(?![a-z])|[A-Z]?[a-z]+", name)}


# ---- frames by name --------------------------------------------------------------------
_FRAME_KINDS = {
    pin.FrameType.BODY: "link",
    pin.FrameType.JOINT: "joint",
    pin.FrameType.FIXED_JOINT: "fixed joint",
    pin.FrameType.OP_FRAME: "operational frame",
    pin.FrameType.SENSOR: "sensor",
}


def frame_kind(frame: pin.Frame) -> str:
    """What a frame is, in URDF words: link, joint, fixed joint, ..."""
    return _FRAME_KINDS.get(frame.type, str(frame.type))


def frame_id_of(model: pin.Model, frame: str, robot: str) -> int:
    """Id of the named frame of `model`; RobotError listing the available frames if absent.

    A name shared by frames of several kinds (a link and the fixed joint above it, as the Z1
    arm's `gripperStator`) is the link's frame.
    """
    matches = [i for i, f in enumerate(model.frames) if f.name == frame]
    if not matches:
        links = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
        shown = links[-12:][::-1]
        more = f" and {len(links) - len(shown)} more" if len(links) > len(shown) else ""
        raise RobotError(
            f"{robot} has no frame {frame!r}; available frames include {', '.join(shown)}{more}"
        )
    if len(matches) == 1:
        return matches[0]
    bodies = [i for i in matches if model.frames[i].type == pin.FrameType.BODY]
    if len(bodies) == 1:
        return bodies[0]
    kinds = ", ".join(frame_kind(model.frames[i]) for i in matches)
    raise RobotError(
        f"{robot}: {len(matches)} frames are named {frame!r} ({kinds}) and none is a link; "
        "rename one in the URDF or choose another frame"
    )


def links_on(model: pin.Model, joint: int) -> list[str]:
    """Names of the link (BODY) frames that `joint` moves directly, in model order."""
    return [f.name for f in model.frames if f.type == pin.FrameType.BODY and f.parentJoint == joint]


def path_to(model: pin.Model, joint: int) -> list[int]:
    """Joint ids from the base to `joint` (the universe, 0, left out)."""
    out = []
    while joint > 0:
        out.append(joint)
        joint = model.parents[joint]
    return out[::-1]


def _finger_link(link: str, joint: str) -> bool:
    """A finger or jaw link: named so, or moved by a joint named like a gripper (Z1's
    `gripperMover` of `jointGripper`), unless it is named like a tool point."""
    named = words(link)
    if named & _FINGER_WORDS:
        return True
    return bool(words(joint) & _GRIPPER_JOINT_WORDS) and not named & _TOOL_WORDS


def gripper_joints(model: pin.Model) -> list[bool]:
    """Per joint id: a gripper joint, which moves nothing but finger and jaw links (its own
    and every link after it). A wrist roll that turns the gripper's body is none (SO-100)."""
    fingers_only = [True] * model.njoints
    for f in model.frames:
        if f.type == pin.FrameType.BODY and f.parentJoint > 0:
            j = f.parentJoint
            fingers_only[j] &= _finger_link(f.name, model.names[j])
    for j in range(model.njoints - 1, 0, -1):  # children come after their parents
        fingers_only[model.parents[j]] &= fingers_only[j]
    fingers_only[0] = False
    return fingers_only


def main_chain_end(model: pin.Model, mimic: Collection[str] = ()) -> int:
    """Joint id of the main chain's last joint (see the module's docstring)."""
    gripper = gripper_joints(model)
    score = [0] * model.njoints
    for j in range(1, model.njoints):
        score[j] = score[model.parents[j]] + (model.names[j] not in mimic)
    eligible = [j for j in range(1, model.njoints) if not gripper[j]]
    eligible = eligible or list(range(1, model.njoints))  # a hand alone: every joint
    best = max(score[j] for j in eligible)
    return [j for j in eligible if score[j] == best][-1]


def default_frame(model: pin.Model, mimic: Collection[str] = ()) -> str:
    """The default end-effector frame: the tool-point link of the main chain."""
    return tool_link(model, main_chain_end(model, mimic))[0]


def tool_link(model: pin.Model, end: int) -> tuple[str, tuple[str, ...]]:
    """The tool-point link among the links on the chain that ends at joint `end`, and the
    sensor links passed over for it."""
    links = [n for n in links_on(model, end) if not words(n) & _FINGER_WORDS]
    links = links or links_on(model, end)
    sensors = tuple(n for n in links if words(n) & _SENSOR_WORDS)
    kept = [n for n in links if n not in sensors]
    passed, kept = (sensors, kept) if kept else ((), links)  # sensors alone: one of them
    for preferred in _PREFERRED:
        named = [n for n in kept if words(n) & preferred]
        if named:
            return named[-1], passed
    return kept[-1], passed


def planned_joints(model: pin.Model, frame_id: int, mimic: Collection[str] = ()) -> tuple:
    """Names of the movable joints from the base to the frame, mimic joints and slow joints
    (`slow_joints`: a torso) excepted."""
    path = path_to(model, model.frames[frame_id].parentJoint)
    chain = [model.names[j] for j in path if model.names[j] not in mimic]
    slow = {s.joint for s in slow_joints(model, chain)}
    return tuple(n for n in chain if n not in slow)


@dataclass(frozen=True)
class SlowJoint:
    """A joint held by default: its velocity limit is far below its chain's (a torso)."""

    joint: str
    velocity: float  # its velocity limit (m/s or rad/s)
    chain: float  # the median velocity limit of the chain's joints
    unit: str  # "m" or "rad"


def slow_joints(model: pin.Model, chain: Collection[str]) -> tuple[SlowJoint, ...]:
    """The joints of `chain` whose velocity limit is SLOW_FACTOR times below the median of the
    chain's given limits (0 or inf: not given)."""
    ids = [model.getJointId(n) for n in chain]
    limits = {j: float(model.velocityLimit[model.joints[j].idx_v]) for j in ids}
    given = sorted(v for v in limits.values() if 0 < v < math.inf)
    if len(given) < 3:  # no chain to compare with
        return ()
    median = float(statistics.median(given))
    return tuple(
        SlowJoint(model.names[j], v, median, _unit(model, j))
        for j, v in limits.items()
        if 0 < v < median / SLOW_FACTOR
    )


def _unit(model: pin.Model, joint: int) -> str:
    return "m" if model.joints[joint].shortname().startswith("JointModelP") else "rad"


def frame_movers(robot: Robot) -> tuple[str, ...]:
    """The joints that can move the robot's frame: those on the chain from the base to it,
    with the master of each mimic joint there in its place."""
    model = robot.model
    masters = {m.joint: m.master for m in robot.mimic}
    path = path_to(model, model.frames[robot.frame_id].parentJoint)
    return tuple(dict.fromkeys(masters.get(model.names[j], model.names[j]) for j in path))


def check_moves_frame(robot: Robot, joints: Collection[str]) -> None:
    """TaskError naming the planned joints that cannot move the robot's frame."""
    movers = frame_movers(robot)
    bad = [j for j in joints if j not in movers]
    if not bad:
        return
    one = len(bad) == 1
    raise TaskError(
        f"{robot.name}: joint{'' if one else 's'} {', '.join(bad)} cannot move the frame "
        f"{robot.frame} ({'it is' if one else 'they are'} not on the chain from the base to "
        f"it: {', '.join(movers) or 'none'}); plan joints of that chain, or choose a frame "
        f"{'it moves' if one else 'they move'} (--frame, load_robot(frame=...))"
    )


def held_notes(robot: Robot, joints: Collection[str]) -> list[str]:
    """A line for each joint on the chain to the robot's frame that `joints` leave out because
    it is slow (`slow_joints`), saying how to plan it."""
    model = robot.model
    followers = {m.joint for m in robot.mimic}
    path = path_to(model, model.frames[robot.frame_id].parentJoint)
    chain = [model.names[j] for j in path if model.names[j] not in followers]
    out = []
    for s in slow_joints(model, chain):
        if s.joint in joints:
            continue
        with_it = ",".join(n for n in chain if n in joints or n == s.joint)
        out.append(
            f"{s.joint} is held: its velocity limit, {s.velocity:.3g} {s.unit}/s, is "
            f"{s.chain / s.velocity:.0f}x below the median of its chain's ({s.chain:.3g}); to "
            f"plan it, name it: --joints {with_it} (make_task(..., joints=...))"
        )
    return out


_MOVED = ("describe", "format_description", "RobotInfo", "JointInfo", "FrameInfo", "ChainInfo")


def __getattr__(name: str) -> object:
    """`describe` and its types, moved to `description.py`: old imports keep working."""
    if name in _MOVED:
        from . import description

        return getattr(description, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
