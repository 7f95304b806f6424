"""Loading a robot (`load_robot`): a known name or any URDF file into a kinematics-only `Robot`.

Resolves the built-in robots' files (`ur5` from example-robot-data, the generated ones from
robots/ or their generator text), `package://` folders and the default end-effector frame, and
turns Pinocchio's and urdfdom's parse failures into RobotError messages.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

from .errors import RobotError
from .robot import Robot, c_stderr_captured, frame_id_of, urdfdom_reason
from .urdfgen import GENERATORS

__all__ = ["KNOWN_ROBOTS", "ROBOTS_DIR", "load_robot"]

#: Known robot names and their default end-effector frames.
KNOWN_ROBOTS: dict[str, str] = {"ur5": "tool0", "scara": "ee", "planar10": "ee"}

#: Committed URDFs of the generated robots (present in a source checkout / editable install).
ROBOTS_DIR = Path(__file__).resolve().parents[1] / "robots"


def load_robot(
    name_or_path: str | os.PathLike[str],
    frame: str | None = None,
    package_dirs: Sequence[str | os.PathLike[str]] | None = None,
) -> Robot:
    """Load a known robot (`ur5`, `scara`, `planar10`) or any URDF file, kinematics only.

    Default frame: `tool0` for ur5, `ee` for scara/planar10, and for another URDF the last link
    (BODY frame) attached to the last joint of the kinematic chain. `package://` URIs resolve
    against `package_dirs`, then the file's folder and its parents.
    """
    extra = tuple(str(Path(d)) for d in (package_dirs or ()))
    key = str(name_or_path).lower() if isinstance(name_or_path, str) else None
    if key in KNOWN_ROBOTS:
        if key == "ur5":
            path, dirs = _ur5_urdf()
            model = _build_from_file(path)
            return _make_robot("ur5", model, frame or "tool0", path, (*extra, *dirs))
        path = ROBOTS_DIR / f"{key}.urdf"
        if path.is_file():
            model = _build_from_file(path)
            return _make_robot(key, model, frame or "ee", path, (*extra, str(ROBOTS_DIR)))
        # Non-editable install: robots/ is not shipped, the generator text is the same model.
        xml = GENERATORS[key]()
        model = _build_from_xml(xml, key)
        return _make_robot(key, model, frame or "ee", None, extra, xml)

    path = Path(name_or_path)
    text = str(name_or_path)
    looks_like_path = (
        not isinstance(name_or_path, str)
        or os.sep in text
        or "/" in text
        or path.suffix.lower() in (".urdf", ".xml")
        or path.exists()
    )
    if not looks_like_path:
        raise RobotError(
            f"unknown robot {text!r}: known robots are {', '.join(KNOWN_ROBOTS)} "
            "(or give the path of a URDF file)"
        )
    if not path.exists():
        raise RobotError(f"URDF file not found: {text}")
    if not path.is_file():
        raise RobotError(f"not a URDF file (a folder?): {text}")
    path = path.resolve()
    model = _build_from_file(path)
    parents = [str(p) for p in (path.parent, *list(path.parents)[1:3])]
    name = model.name or path.stem
    return _make_robot(name, model, frame or _last_frame(model), path, (*extra, *parents))


def _ur5_urdf() -> tuple[Path, tuple[str, ...]]:
    """Path of example-robot-data's UR5 URDF and its package folder, without loading meshes."""
    try:
        from example_robot_data.robots_loader import ROBOTS
        from example_robot_data.utils import getModelPath
    except ImportError as exc:
        raise RobotError(
            f"ur5 needs the package example-robot-data-loaders (pip install it): {exc}"
        ) from None
    loader = ROBOTS["ur5"]
    sub = os.path.join(loader.path, loader.urdf_subpath, loader.urdf_filename)
    try:
        model_path = getModelPath(sub)
    except OSError as exc:
        raise RobotError(f"example-robot-data's UR5 URDF not found: {exc}") from None
    # URDF meshes are package://example-robot-data/robots/..., so the package folder is ../..
    return Path(os.path.normpath(os.path.join(model_path, sub))), (
        os.path.normpath(os.path.join(model_path, "../..")),
    )


def _build_from_file(path: Path) -> pin.Model:
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise RobotError(f"malformed URDF {path}: not well-formed XML ({exc})") from None
    except OSError as exc:
        raise RobotError(f"cannot read URDF {path}: {exc.strerror or exc}") from None
    _check_root(root, str(path))
    with c_stderr_captured() as log:
        try:
            return pin.buildModelFromUrdf(str(path))
        except (ValueError, RuntimeError) as exc:
            error = exc
    raise RobotError(f"malformed URDF {path}: {urdfdom_reason(log) or error}")


def _build_from_xml(xml: str, name: str) -> pin.Model:
    _check_root(ET.fromstring(xml), name)
    with c_stderr_captured() as log:
        try:
            return pin.buildModelFromXML(xml)
        except (ValueError, RuntimeError) as exc:
            error = exc
    raise RobotError(f"malformed URDF for {name}: {urdfdom_reason(log) or error}")


def _check_root(root: ET.Element, where: str) -> None:
    if root.tag != "robot":
        raise RobotError(f"malformed URDF {where}: root element is <{root.tag}>, expected <robot>")


def _make_robot(
    name: str,
    model: pin.Model,
    frame: str,
    path: Path | None,
    package_dirs: tuple[str, ...],
    xml: str | None = None,
) -> Robot:
    if model.nq != model.nv:
        kinds = sorted({j.shortname() for j in model.joints if j.nq != j.nv})
        raise RobotError(
            f"{name}: nq = {model.nq} but nv = {model.nv} ({', '.join(kinds)}); continuous, "
            "spherical, planar and floating joints are not supported: use bounded revolute or "
            "prismatic joints"
        )
    if model.nq == 0:
        raise RobotError(f"{name}: the URDF has no movable joint")
    names: list[str] = []
    for jid in range(1, model.njoints):
        joint, jname = model.joints[jid], model.names[jid]
        names += [jname] if joint.nq == 1 else [f"{jname}[{i}]" for i in range(joint.nq)]
    fid = frame_id_of(model, frame, name)
    return Robot(
        name=name,
        model=model,
        data=model.createData(),
        frame=frame,
        frame_id=fid,
        urdf_path=path,
        package_dirs=tuple(dict.fromkeys(package_dirs)),  # dedupe, keep order
        joint_names=tuple(names),
        lower=np.array(model.lowerPositionLimit, dtype=float),
        upper=np.array(model.upperPositionLimit, dtype=float),
        velocity_limit=np.array(model.velocityLimit, dtype=float),
        urdf_xml=xml,
    )


def _last_frame(model: pin.Model) -> str:
    """Name of the last BODY frame attached to the last joint (the tip of the last chain)."""
    last = model.njoints - 1
    bodies = [
        f.name for f in model.frames if f.type == pin.FrameType.BODY and f.parentJoint == last
    ]
    return bodies[-1] if bodies else model.frames[len(model.frames) - 1].name
