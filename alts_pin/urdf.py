"""Loading a robot (`load_robot`): a known name or any URDF file into a kinematics-only `Robot`.

Resolves the built-in robots' files (`ur5` from example-robot-data, the generated ones from
robots/ or their generator text), `package://` folders, the default end-effector frame and
planned joints (alts_pin/chains.py), the URDF's `<mimic>` tags, and turns Pinocchio's and
urdfdom's parse failures into RobotError messages. Revolute, continuous and prismatic joints.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

from . import arguments, urdfdoc
from .chains import default_frame, frame_id_of, planned_joints
from .errors import RobotError
from .robot import CONTINUOUS, Mimic, Robot, c_stderr_captured, urdfdom_reason
from .urdfdoc import MAX_URDF_JOINTS, UrdfDocument
from .urdfgen import GENERATORS

__all__ = ["KNOWN_ROBOTS", "MAX_URDF_JOINTS", "ROBOTS_DIR", "load_robot"]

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

    Default frame: `tool0` for ur5, `ee` for scara/planar10, and for another URDF the tool
    point of its main chain (see alts_pin/chains.py). `package://` URIs resolve against
    `package_dirs`, then the file's folder and its parents. Only a built-in name makes a
    built-in robot (`Robot.builtin`), whatever a file's `<robot name>`.
    """
    arguments.path(name_or_path, "name_or_path", RobotError)
    arguments.text(frame, "frame", RobotError)
    extra = tuple(str(Path(d)) for d in arguments.paths(package_dirs, "package_dirs", RobotError))
    key = str(name_or_path).lower() if isinstance(name_or_path, str) else None
    if key in KNOWN_ROBOTS:
        frame = frame or KNOWN_ROBOTS[key]
        if key == "ur5":
            path, dirs = _ur5_urdf()
            built = _build_from_file(path)
            return _make_robot("ur5", built, frame, path, (*extra, *dirs), builtin=key)
        path = ROBOTS_DIR / f"{key}.urdf"
        if path.is_file():
            built = _build_from_file(path)
            return _make_robot(key, built, frame, path, (*extra, str(ROBOTS_DIR)), builtin=key)
        # Non-editable install: robots/ is not shipped, the generator text is the same model.
        xml = GENERATORS[key]()
        built = _build_from_xml(xml, key)
        return _make_robot(key, built, frame, None, extra, builtin=key)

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
    if not os.path.lexists(path):
        raise RobotError(f"URDF file not found: {text}")
    try:
        path = path.resolve()
    except OSError as exc:  # a relative path in a working folder that was deleted
        raise RobotError(f"cannot find URDF file {text}: {exc.strerror or exc}") from None
    built = _build_from_file(path)
    parents = [str(p) for p in (path.parent, *list(path.parents)[1:3])]
    name = built[0].name or path.stem
    return _make_robot(name, built, frame, path, (*extra, *parents))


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


def _build_from_file(path: Path) -> tuple[pin.Model, UrdfDocument]:
    return _build(urdfdoc.read(path))


def _build_from_xml(xml: str, name: str) -> tuple[pin.Model, UrdfDocument]:
    return _build(urdfdoc.parse(xml, f"URDF for {name}"))


def _build(doc: UrdfDocument) -> tuple[pin.Model, UrdfDocument]:
    """Let Pinocchio build the model from the checked document's text (never from the file,
    which its own parser may read differently); urdfdom's complaint (on C stderr) becomes the
    error's reason."""
    with c_stderr_captured() as log:
        try:
            return pin.buildModelFromXML(doc.text), doc
        except (ValueError, RuntimeError) as exc:
            error = exc
    raise RobotError(f"malformed {doc.where}: {urdfdom_reason(log) or error}")


def _make_robot(
    name: str,
    built: tuple[pin.Model, UrdfDocument],
    frame: str | None,
    path: Path | None,
    package_dirs: tuple[str, ...],
    builtin: str | None = None,
) -> Robot:
    model, doc = built
    root = doc.root
    _check_joints(model, name)
    mimic = _mimic(root, model, name)
    followers = {m.joint for m in mimic}
    frame = frame or default_frame(model, followers)
    fid = frame_id_of(model, frame, name)
    joints = list(model.joints)[1:]
    continuous = np.array([j.shortname() in CONTINUOUS for j in joints], dtype=bool)
    idx_q = np.array([j.idx_q for j in joints], dtype=int)
    # Per joint; a continuous joint (cos, sin in Pinocchio's q) is an angle without limits.
    lower = np.where(continuous, -np.inf, np.asarray(model.lowerPositionLimit, float)[idx_q])
    upper = np.where(continuous, np.inf, np.asarray(model.upperPositionLimit, float)[idx_q])
    return Robot(
        name=name,
        model=model,
        data=model.createData(),
        frame=frame,
        frame_id=fid,
        urdf_path=path,
        package_dirs=tuple(dict.fromkeys(package_dirs)),  # dedupe, keep order
        joint_names=tuple(model.names[1:]),
        lower=lower,
        upper=upper,
        velocity_limit=np.array(model.velocityLimit, dtype=float),
        urdf_xml=doc.text,
        urdf_sha256=doc.sha256,
        builtin=builtin,
        mimic=mimic,
        default_joints=planned_joints(model, fid, followers),
    )


def _check_joints(model: pin.Model, name: str) -> None:
    """RobotError naming the joints that are not revolute, continuous or prismatic."""
    if model.nq == 0:
        raise RobotError(f"{name}: the URDF has no movable joint")
    bad = [
        f"{model.names[j]} ({model.joints[j].shortname()})"
        for j in range(1, model.njoints)
        if model.joints[j].nv != 1
        or (model.joints[j].nq != 1 and model.joints[j].shortname() not in CONTINUOUS)
    ]
    if bad:
        raise RobotError(
            f"{name}: joint{'s' * (len(bad) > 1)} {', '.join(bad)} not supported: only "
            "revolute, continuous and prismatic joints are (spherical, planar and floating "
            f"joints are not); make {'them' if len(bad) > 1 else 'it'} fixed or remove "
            f"{'them' if len(bad) > 1 else 'it'} from the URDF"
        )


def _mimic(root: ET.Element, model: pin.Model, name: str) -> tuple[Mimic, ...]:
    """The URDF's `<mimic>` tags, each joint following an independent master."""
    raw: dict[str, tuple[str, float, float]] = {}
    for el in root.iter("joint"):
        tag = el.find("mimic")
        if tag is None or el.get("name") not in model.names:
            continue  # not a movable joint of the model (a fixed joint cannot move)
        joint = el.get("name")
        try:
            mul = float(tag.get("multiplier", "1"))
            off = float(tag.get("offset", "0"))
        except ValueError:
            raise RobotError(f"{name}: joint {joint!r} has a non-numeric <mimic>") from None
        master = tag.get("joint")
        if (
            master not in model.names
            or master == "universe"
            or not (np.isfinite(mul) and np.isfinite(off))
        ):
            raise RobotError(
                f"{name}: joint {joint!r} mimics {master!r}, which is not a movable joint of "
                "the URDF (or its multiplier/offset is not finite)"
            )
        raw[joint] = (master, mul, off)
    out = []
    for joint, (master, mul, off) in raw.items():
        seen = {joint}
        while master in raw:  # a mimic of a mimic: compose down to an independent master
            if master in seen:
                raise RobotError(f"{name}: <mimic> joints form a cycle through {joint!r}")
            seen.add(master)
            up, m2, o2 = raw[master]
            master, mul, off = up, mul * m2, mul * o2 + off
        out.append(Mimic(joint, master, mul, off))
    return tuple(out)
