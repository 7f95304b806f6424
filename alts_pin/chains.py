"""The kinematic tree of a robot: its chains, the default end-effector frame and planned joints,
and a description of a URDF's joints, frames and chains (`describe`, `format_description`).

The main chain is the one with the most movable joints (mimic joints not counted) that passes
no finger or gripper joint; ties go to the last in Pinocchio's depth-first order. The default
frame is a link on the main chain's last joint, named like a tool point if one is (tcp, tool,
ee, flange, hand, in this order of preference), finger and jaw links excepted; the default
planned joints are the movable joints from the base to the frame, mimic joints excepted.
"""

from __future__ import annotations

import re
from collections.abc import Collection
from dataclasses import dataclass
from typing import TYPE_CHECKING

import pinocchio as pin

from .errors import RobotError

if TYPE_CHECKING:  # robot.py imports this module: the types only, no import cycle
    from .robot import Mimic, Robot

__all__ = [
    "ChainInfo",
    "FrameInfo",
    "JointInfo",
    "RobotInfo",
    "default_frame",
    "describe",
    "format_description",
    "frame_id_of",
    "frame_kind",
    "planned_joints",
]

# Words of a hand's or gripper's joints and links (names split at _, digits and camelCase).
_FINGER_WORDS = frozenset(
    "finger fingers fingertip thumb index middle ring little pinky mrl knuckle jaw claw phalanx"
    .split()
)  # fmt: skip
# A joint named "gripper" moves a jaw; a link named so is the tool's body, a fine frame.
_GRIPPER_JOINT_WORDS = _FINGER_WORDS | {"gripper"}
# Tool-point names, most preferred first.
_PREFERRED = (
    frozenset({"tcp"}),
    frozenset({"tool"}),
    frozenset({"ee", "eef", "effector", "endeffector"}),
    frozenset({"flange"}),
    frozenset({"hand"}),
)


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


def _links_on(model: pin.Model, joint: int) -> list[str]:
    """Names of the link (BODY) frames that `joint` moves directly, in model order."""
    return [f.name for f in model.frames if f.type == pin.FrameType.BODY and f.parentJoint == joint]


def _path(model: pin.Model, joint: int) -> list[int]:
    """Joint ids from the base to `joint` (the universe, 0, left out)."""
    out = []
    while joint > 0:
        out.append(joint)
        joint = model.parents[joint]
    return out[::-1]


def _gripper_joints(model: pin.Model) -> list[bool]:
    """Per joint id: a finger or gripper joint (by its or its link's name), or after one."""
    out = [False] * model.njoints
    for j in range(1, model.njoints):  # Pinocchio orders parents before their children
        links = _links_on(model, j)
        named = words(model.names[j]) | (words(links[0]) if links else set())
        out[j] = out[model.parents[j]] or bool(named & _GRIPPER_JOINT_WORDS)
    return out


def main_chain_end(model: pin.Model, mimic: Collection[str] = ()) -> int:
    """Joint id of the main chain's last joint (see the module's docstring)."""
    gripper = _gripper_joints(model)
    score = [0] * model.njoints
    for j in range(1, model.njoints):
        score[j] = score[model.parents[j]] + (model.names[j] not in mimic)
    eligible = [j for j in range(1, model.njoints) if not gripper[j]]
    eligible = eligible or list(range(1, model.njoints))  # a hand alone: every joint
    best = max(score[j] for j in eligible)
    return [j for j in eligible if score[j] == best][-1]


def default_frame(model: pin.Model, mimic: Collection[str] = ()) -> str:
    """The default end-effector frame: the tool-point link of the main chain."""
    return _tool_link(model, main_chain_end(model, mimic))


def _tool_link(model: pin.Model, end: int) -> str:
    """The tool-point link among the links on the chain that ends at joint `end`."""
    links = _links_on(model, end)
    kept = [n for n in links if not words(n) & _FINGER_WORDS] or links
    for preferred in _PREFERRED:
        named = [n for n in kept if words(n) & preferred]
        if named:
            return named[-1]
    return kept[-1]


def planned_joints(model: pin.Model, frame_id: int, mimic: Collection[str] = ()) -> tuple:
    """Names of the movable joints from the base to the frame, mimic joints excepted."""
    path = _path(model, model.frames[frame_id].parentJoint)
    return tuple(model.names[j] for j in path if model.names[j] not in mimic)


# ---- describing a robot --------------------------------------------------------------------
@dataclass(frozen=True)
class JointInfo:
    """One movable joint: kind (revolute, continuous, prismatic), limits, what it follows."""

    name: str
    kind: str
    lower: float
    upper: float
    velocity: float
    parent: str | None  # the joint before it (None: attached to the base)
    mimic: Mimic | None
    gripper: bool  # a finger or gripper joint, or after one


@dataclass(frozen=True)
class FrameInfo:
    """One Pinocchio frame: its name, kind (link, joint, fixed joint, ...), the joint moving it."""

    name: str
    kind: str
    joint: str


@dataclass(frozen=True)
class ChainInfo:
    """The joints from the base to a tip; `branch` is the last joint shared with the main one."""

    joints: tuple[str, ...]
    main: bool
    branch: str | None


@dataclass(frozen=True)
class RobotInfo:
    """What `load_robot` made of a URDF, and the defaults a task would use."""

    name: str
    builtin: str | None
    urdf: str | None
    frame: str
    default_frame: str
    default_joints: tuple[str, ...]
    held: tuple[tuple[str, float], ...]  # joints not planned by default, at default_q_fixed
    joints: tuple[JointInfo, ...]
    frames: tuple[FrameInfo, ...]
    chains: tuple[ChainInfo, ...]
    shared_names: tuple[tuple[str, tuple[str, ...]], ...]  # a name, the kinds of its frames


def describe(robot: Robot) -> RobotInfo:
    """The joints, frames and chains of `robot` and its defaults (frame, planned, held joints)."""
    model = robot.model
    mimic = {m.joint: m for m in robot.mimic}
    end = main_chain_end(model, mimic)  # the main chain, searched once for the frame and chains
    gripper = _gripper_joints(model)
    joints = tuple(
        JointInfo(
            name=model.names[j],
            kind=_kind(robot, j - 1),
            lower=float(robot.lower[j - 1]),
            upper=float(robot.upper[j - 1]),
            velocity=float(robot.velocity_limit[j - 1]),
            parent=model.names[model.parents[j]] if model.parents[j] > 0 else None,
            mimic=mimic.get(model.names[j]),
            gripper=gripper[j],
        )
        for j in range(1, model.njoints)
    )
    frames = tuple(
        FrameInfo(f.name, frame_kind(f), model.names[f.parentJoint]) for f in model.frames
    )
    kinds: dict[str, list[str]] = {}
    for f in frames:
        kinds.setdefault(f.name, []).append(f.kind)
    q_fixed = robot.default_q_fixed()
    held = tuple(
        (n, float(q_fixed[k]))
        for k, n in enumerate(robot.joint_names)
        if n not in robot.default_joints
    )
    return RobotInfo(
        name=robot.name,
        builtin=robot.builtin,
        urdf=None if robot.urdf_path is None else str(robot.urdf_path),
        frame=robot.frame,
        default_frame=_tool_link(model, end),
        default_joints=robot.default_joints,
        held=held,
        joints=joints,
        frames=frames,
        chains=_chains(model, end),
        shared_names=tuple((n, tuple(k)) for n, k in kinds.items() if len(k) > 1),
    )


def _kind(robot: Robot, k: int) -> str:
    if robot.continuous[k]:
        return "continuous"
    return "revolute" if robot.revolute[k] else "prismatic"


def _chains(model: pin.Model, main_end: int) -> tuple[ChainInfo, ...]:
    """The main chain, then one chain per other tip (a joint without children)."""
    main = _path(model, main_end)
    has_child = {model.parents[j] for j in range(1, model.njoints)}
    out = [ChainInfo(tuple(model.names[j] for j in main), True, None)]
    for tip in range(1, model.njoints):
        if tip in has_child or tip == main_end:
            continue
        path = _path(model, tip)
        shared = [j for j in path if j in main]
        out.append(
            ChainInfo(
                tuple(model.names[j] for j in path),
                False,
                model.names[shared[-1]] if shared else None,
            )
        )
    return tuple(out)


def format_description(info: RobotInfo) -> str:
    """`describe`'s answer as text: joints, chains, link frames per joint, the defaults."""
    where = f"built-in robot {info.builtin}" if info.builtin else "a user's URDF"
    lines = [f"{info.name} ({where}{f', {info.urdf}' if info.urdf else ''})"]
    lines.append(f"joints ({len(info.joints)}): kind, limits, velocity limit")
    width = max(len(j.name) for j in info.joints)
    for j in info.joints:
        unit = "m" if j.kind == "prismatic" else "rad"
        limits = "unbounded" if j.kind == "continuous" else f"[{j.lower:.4g}, {j.upper:.4g}] {unit}"
        notes = []
        if j.mimic is not None:
            notes.append(f"mimics {j.mimic.master} (× {j.mimic.multiplier:g} + {j.mimic.offset:g})")
        if j.gripper:
            notes.append("gripper")
        extra = f"  ({'; '.join(notes)})" if notes else ""
        lines.append(
            f"  {j.name:<{width}}  {j.kind:<10}  {limits:<24}  {j.velocity:.4g} {unit}/s{extra}"
        )
    lines.append("chains from the base (* = the main chain):")
    for c in info.chains:
        if c.main:
            lines.append(f"  * {', '.join(c.joints)}")
            continue
        rest = c.joints[c.joints.index(c.branch) + 1 :] if c.branch else c.joints
        start = f"after {c.branch}" if c.branch else "from the base"
        lines.append(f"    {start}: {', '.join(rest)}")
    lines.append("link frames, by the joint that moves them:")
    by_joint: dict[str, list[str]] = {}
    for f in info.frames:
        if f.kind == "link":
            by_joint.setdefault(f.joint, []).append(f.name)
    for joint, names in by_joint.items():
        lines.append(f"  {joint}: {', '.join(names)}")
    for name, kinds in info.shared_names:
        lines.append(
            f"frame name {name!r} is shared by a {' and a '.join(kinds)}: it means the link"
        )
    chosen = "" if info.frame == info.default_frame else f" (loaded with frame {info.frame})"
    lines.append(f"default frame: {info.default_frame}{chosen}")
    lines.append(
        f"planned joints by default ({len(info.default_joints)}): {', '.join(info.default_joints)}"
    )
    if info.held:
        mimic = {j.name: j.mimic for j in info.joints if j.mimic is not None}
        held = [
            f"{n} = {v:.4g}" + (f" (follows {mimic[n].master})" if n in mimic else "")
            for n, v in info.held
        ]
        lines.append(f"held (q_fixed): {', '.join(held)}")
    return "\n".join(lines)
