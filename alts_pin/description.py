"""A robot described: its joints, frames and chains, and the defaults a task would use with the
reasons for them (`describe`, `format_description`; what `alts-pin robots --urdf` prints).

The defaults themselves are chosen in `chains.py`; this module only says what they are and why.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from .chains import (
    frame_kind,
    gripper_joints,
    held_notes,
    main_chain_end,
    path_to,
    tool_link,
)

if TYPE_CHECKING:
    from .robot import Mimic, Robot

__all__ = ["ChainInfo", "FrameInfo", "JointInfo", "RobotInfo", "describe", "format_description"]

#: A planned joint moving the frame's position less than this (m per rad or m) only turns it.
_TURNS_ONLY = 1e-9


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
    gripper: bool  # a gripper joint: it moves nothing but finger and jaw links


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
    main_end: str = ""  # the main chain's last joint, which moves the default frame
    sensors_passed: tuple[str, ...] = ()  # sensor links there, never the default frame
    held_slow: tuple[str, ...] = ()  # a line per slow joint held by default, how to plan it
    turns_only: tuple[str, ...] = ()  # planned joints that turn the frame without moving it


def describe(robot: Robot) -> RobotInfo:
    """The joints, frames and chains of `robot` and its defaults (frame, planned, held joints)."""
    model = robot.model
    mimic = {m.joint: m for m in robot.mimic}
    end = main_chain_end(model, mimic)  # the main chain, searched once for the frame and chains
    gripper = gripper_joints(model)
    frame, sensors = tool_link(model, end)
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
        default_frame=frame,
        default_joints=robot.default_joints,
        held=held,
        joints=joints,
        frames=frames,
        chains=_chains(model, end),
        shared_names=tuple((n, tuple(k)) for n, k in kinds.items() if len(k) > 1),
        main_end=model.names[end],
        sensors_passed=sensors,
        held_slow=tuple(held_notes(robot, robot.default_joints)),
        turns_only=_turns_only(robot),
    )


def _turns_only(robot: Robot) -> tuple[str, ...]:
    """The default planned joints that never move the frame's position (a roll about the tool
    axis: UR5's wrist_3), at the neutral posture, the middle of the limits and 3 drawn ones."""
    rng = np.random.default_rng(0)  # a description, the same every time
    postures = [robot.neutral(), robot.middle(), *(robot.random_q(rng) for _ in range(3))]
    idx = robot.joint_indices(robot.default_joints)
    moved = np.max([np.linalg.norm(robot.jacobian(q)[:3, idx], axis=0) for q in postures], axis=0)
    return tuple(n for n, m in zip(robot.default_joints, moved, strict=True) if m < _TURNS_ONLY)


def _kind(robot: Robot, k: int) -> str:
    if robot.continuous[k]:
        return "continuous"
    return "revolute" if robot.revolute[k] else "prismatic"


def _chains(model: pin.Model, main_end: int) -> tuple[ChainInfo, ...]:
    """The main chain, then one chain per other tip (a joint without children)."""
    main = path_to(model, main_end)
    has_child = {model.parents[j] for j in range(1, model.njoints)}
    out = [ChainInfo(tuple(model.names[j] for j in main), True, None)]
    for tip in range(1, model.njoints):
        if tip in has_child or tip == main_end:
            continue
        path = path_to(model, tip)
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
    lines.append(
        f"default frame: {info.default_frame}{chosen}, the tool point on {info.main_end} (the "
        "main chain's last joint)"
    )
    if info.sensors_passed:
        lines.append(f"  passed over as sensors: {', '.join(info.sensors_passed)}")
    lines.append(
        f"planned joints by default ({len(info.default_joints)}): {', '.join(info.default_joints)}"
    )
    for name in info.turns_only:
        lines.append(
            f"  {name} turns the frame without moving its position: position targets leave it "
            "where it starts (give joint values or a pose to move it)"
        )
    lines.extend(f"  {note}" for note in info.held_slow)
    if info.held:
        mimic = {j.name: j.mimic for j in info.joints if j.mimic is not None}
        held = [
            f"{n} = {v:.4g}" + (f" (follows {mimic[n].master})" if n in mimic else "")
            for n, v in info.held
        ]
        lines.append(f"held (q_fixed): {', '.join(held)}")
    return "\n".join(lines)
