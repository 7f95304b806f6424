"""The URDF document: read once, parsed by a hardened parser, checked, and re-serialised as the
one text that Pinocchio (urdfdom's tinyxml2) and every later reader build from.

The parser is defusedxml's: a DOCTYPE (DTD), an entity or an external reference is refused, so
no reader can find a second document hidden inside it; nesting depth, element count and the file
size are bounded while it parses. The checks are what urdfdom accepts silently but a plan cannot
use, and the work a model costs: the tree (unique names, one parent per link, one root, no
cycle), every number (finite, below 1e12), joint axes (refused below a sane norm, normalised
otherwise), the joint count and the memory of Pinocchio's model data (it grows as nv³).
"""

from __future__ import annotations

import hashlib
import io
import math
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass

from defusedxml import DefusedXmlException
from defusedxml.ElementTree import iterparse

from .errors import RobotError
from .files import read_bounded

__all__ = [
    "MAX_URDF_BYTES",
    "MAX_URDF_JOINTS",
    "MODEL_MEMORY",
    "UrdfDocument",
    "model_bytes",
    "parse",
    "read",
]

#: The largest URDF file read (the biggest real ones, with inline meshes' metadata, are ~1 MB).
MAX_URDF_BYTES = 16 * 2**20
#: The deepest element nesting (a URDF nests ~6 deep: robot, link, visual, geometry, mesh).
MAX_URDF_DEPTH = 64
#: The most XML elements (a 300-joint URDF with visuals and inertials has ~5,000).
MAX_URDF_ELEMENTS = 200_000
#: The most joints a URDF may have (a humanoid with hands has ~60): model building and our
#: chains grow quickly with the size.
MAX_URDF_JOINTS = 300
#: The most memory Pinocchio's model data may take (`model_bytes`): one copy per Robot, one
#: more in the viewer. 256 MiB allows 155 movable joints.
MODEL_MEMORY = 256 * 2**20
#: An axis shorter than this has no reliable direction (its squares underflow at ~1e-154).
MIN_AXIS_NORM = 1e-6
_BIG = 1e12  # what a URDF number may reach: metres, radians, kg, N, m/s

_MOVABLE_DOF = {"revolute": 1, "continuous": 1, "prismatic": 1, "planar": 3, "floating": 6}
_JOINT_TYPES = frozenset({*_MOVABLE_DOF, "fixed"})


def _attrs(tag: str, names: str, count: int = 1) -> dict[tuple[str, str], int]:
    return {(tag, a): count for a in names.split()}


# (tag, attribute) → how many numbers it holds, for the elements under <link>, <joint> and
# <material> (urdfdom reads these; <gazebo> and <transmission> are free-form and not read here)
_NUMBERS = {
    **_attrs("origin", "xyz rpy", 3),
    **_attrs("axis", "xyz", 3),
    **_attrs("box", "size", 3),
    **_attrs("mesh", "scale", 3),
    **_attrs("color", "rgba", 4),
    **_attrs("limit", "lower upper velocity effort"),
    **_attrs("mimic", "multiplier offset"),
    **_attrs("dynamics", "damping friction"),
    **_attrs("calibration", "rising falling"),
    **_attrs("safety_controller", "soft_lower_limit soft_upper_limit k_position k_velocity"),
    **_attrs("cylinder", "radius length"),
    **_attrs("capsule", "radius length"),
    **_attrs("sphere", "radius"),
    **_attrs("mass", "value"),
    **_attrs("inertia", "ixx ixy ixz iyy iyz izz"),
}


@dataclass(frozen=True)
class UrdfDocument:
    """A checked URDF: its tree, the text Pinocchio builds from (the tree re-serialised), the
    SHA-256 of the bytes read, and where it came from (for messages)."""

    root: ET.Element
    text: str
    sha256: str
    where: str


def model_bytes(nv: int) -> int:
    """What Pinocchio's model data (`model.createData()`) takes for `nv` degrees of freedom:
    eight nv × nv × nv tensors of second-order derivatives dominate (measured: 72 MB at nv =
    100, 518 MB at nv = 200)."""
    return 72 * nv**3 + 200_000 * nv


def read(path: str | os.PathLike) -> UrdfDocument:
    """The checked document of the URDF file `path` (a regular file of at most MAX_URDF_BYTES)."""
    data = read_bounded(path, MAX_URDF_BYTES, "URDF file", RobotError)
    return parse(data, f"URDF {os.fspath(path)}")


def parse(data: bytes | str, where: str) -> UrdfDocument:
    """Parse, check and re-serialise URDF bytes (any XML encoding) or text; RobotError naming
    `where` and the fault."""
    raw = data.encode("utf-8") if isinstance(data, str) else bytes(data)
    if len(raw) > MAX_URDF_BYTES:
        raise RobotError(f"{where} has {len(raw):,} bytes; at most {MAX_URDF_BYTES:,} are read")
    root = _tree(raw, where)
    _check(root, where)
    return UrdfDocument(
        root, ET.tostring(root, encoding="unicode"), hashlib.sha256(raw).hexdigest(), where
    )


def _tree(raw: bytes, where: str) -> ET.Element:
    """The element tree, built by defusedxml with bounds on depth and size as it parses."""
    depth = count = 0
    try:
        events = iterparse(io.BytesIO(raw), ("start", "end"), forbid_dtd=True)
        for event, _ in events:
            if event == "end":
                depth -= 1
                continue
            depth, count = depth + 1, count + 1
            if depth > MAX_URDF_DEPTH:
                raise RobotError(
                    f"malformed {where}: elements nest more than {MAX_URDF_DEPTH} deep"
                )
            if count > MAX_URDF_ELEMENTS:
                raise RobotError(
                    f"{where} has more than {MAX_URDF_ELEMENTS:,} XML elements; that many "
                    "are not loaded"
                )
    except DefusedXmlException as exc:
        what = type(exc).__name__.removesuffix("Forbidden").lower()
        kind = {"dtd": "a DOCTYPE (DTD)", "entities": "an entity declaration"}.get(
            what, "an external reference"
        )
        raise RobotError(
            f"{where} has {kind}: a URDF is plain XML, without DTD or entities, so that every "
            "reader sees the same robot; expand it first (e.g. with xacro) and remove it"
        ) from None
    except ET.ParseError as exc:
        raise RobotError(f"malformed {where}: not well-formed XML ({exc})") from None
    except (ValueError, LookupError) as exc:  # an encoding the parser cannot read
        raise RobotError(f"malformed {where}: cannot read its encoding ({exc})") from None
    return events.root


def _check(root: ET.Element, where: str) -> None:
    """What Pinocchio and urdfdom accept silently but a plan cannot use (module docstring)."""
    if root.tag != "robot":
        raise RobotError(f"malformed {where}: root element is <{root.tag}>, expected <robot>")
    joints = root.findall("joint")
    if len(joints) > MAX_URDF_JOINTS:
        raise RobotError(f"{where} has {len(joints)} joints; at most {MAX_URDF_JOINTS} are loaded")
    for el in (*root.findall("link"), *joints, *root.findall("material")):
        _check_numbers(el, where)
    _check_tree(root.findall("link"), joints, where)
    nv = 0
    for joint in joints:
        kind = joint.get("type")
        nv += _MOVABLE_DOF.get(kind, 0)
        if kind in ("revolute", "continuous", "prismatic"):
            _normalise_axis(joint, where)
    if model_bytes(nv) > MODEL_MEMORY:
        most = max(n for n in range(1, nv) if model_bytes(n) <= MODEL_MEMORY)
        raise RobotError(
            f"{where} has {nv} movable degrees of freedom: Pinocchio's model data alone would "
            f"take ~{model_bytes(nv) / 2**20:,.0f} MiB (it grows as nv³); at most {most} are "
            f"loaded ({MODEL_MEMORY // 2**20} MiB): make the joints you do not plan fixed"
        )


def _check_numbers(element: ET.Element, where: str) -> None:
    """Every number urdfdom reads under `element`: the right count, finite, below 1e12."""
    owner = f"{element.tag} {element.get('name', '?')!r}"
    for el in element.iter():
        for attr, text in el.attrib.items():
            count = _NUMBERS.get((el.tag, attr))
            if count is None:
                continue
            try:
                values = [float(x) for x in text.split()]
            except ValueError:
                values = []
            place = f"{where}: {owner} <{el.tag} {attr}>"
            if len(values) != count:
                raise RobotError(f"{place} has {text[:60]!r}; expected {count} number(s)")
            if not all(math.isfinite(v) and abs(v) < _BIG for v in values):
                raise RobotError(
                    f"{place} has {text[:60]!r}: every number must be finite (and below 1e12)"
                )


def _normalise_axis(joint: ET.Element, where: str) -> None:
    """A unit axis in the document: refused below MIN_AXIS_NORM (underflow, denormals; FK would
    scale the arm), normalised otherwise (Pinocchio would, but not from an underflowed norm)."""
    axis = joint.find("axis")
    if axis is None:
        return  # urdfdom's default, (1, 0, 0)
    xyz = [float(x) for x in axis.get("xyz", "1 0 0").split()]  # checked by _check_numbers
    top = max(abs(x) for x in xyz)
    norm = top * math.sqrt(sum((x / top) ** 2 for x in xyz)) if top > 0 else 0.0
    if not norm >= MIN_AXIS_NORM:
        raise RobotError(
            f"{where}: joint {joint.get('name', '?')!r} has axis {axis.get('xyz')!r}; an axis "
            f"needs three numbers, not all zero, of norm at least {MIN_AXIS_NORM:g} (a direction "
            "that does not underflow)"
        )
    if abs(norm - 1.0) > 1e-12:
        axis.set("xyz", " ".join(repr(x / norm) for x in xyz))


def _check_tree(links: list[ET.Element], joints: list[ET.Element], where: str) -> None:
    """Links and joints form one tree: names unique, each joint between two links, each link the
    child of at most one joint, one root from which every link is reached (no cycle)."""
    names = [el.get("name") for el in links]
    _unique(names, "link", where)
    _unique([el.get("name") for el in joints], "joint", where)
    known, parent_of, children = set(names), {}, {}
    for joint in joints:
        name, kind = joint.get("name"), joint.get("type")
        if kind not in _JOINT_TYPES:
            raise RobotError(
                f"malformed {where}: joint {name!r} has type {kind!r}; a URDF joint is one of "
                f"{', '.join(sorted(_JOINT_TYPES))}"
            )
        ends = []
        for tag in ("parent", "child"):
            found = joint.findall(tag)
            if len(found) != 1:
                raise RobotError(f"malformed {where}: joint {name!r} needs one <{tag} link=...>")
            link = found[0].get("link")
            if link not in known:
                raise RobotError(
                    f"malformed {where}: joint {name!r} <{tag}> names link {link!r}, which is "
                    "not a link of the URDF"
                )
            ends.append(link)
        parent, child = ends
        if child in parent_of:
            raise RobotError(
                f"malformed {where}: link {child!r} is the child of two joints "
                f"({parent_of[child][1]!r} and {name!r}); a URDF is a tree"
            )
        parent_of[child] = (parent, name)
        children.setdefault(parent, []).append(child)
    roots = [n for n in names if n not in parent_of]
    if len(roots) != 1:
        shown = ", ".join(map(repr, roots[:5])) or "none (the joints form a cycle)"
        raise RobotError(
            f"malformed {where}: a URDF has one root link, this one has {len(roots)}: {shown}"
        )
    seen, todo = {roots[0]}, [roots[0]]
    while todo:  # iterative: a deep chain must not exhaust Python's stack
        for child in children.get(todo.pop(), ()):
            seen.add(child)
            todo.append(child)
    if len(seen) != len(names):
        cut = next(n for n in names if n not in seen)
        raise RobotError(
            f"malformed {where}: link {cut!r} is not reached from the root link "
            f"{roots[0]!r}: its joints form a cycle"
        )


def _unique(names: list[str | None], kind: str, where: str) -> None:
    seen: set[str] = set()
    for name in names:
        if not name:
            raise RobotError(f"malformed {where}: a <{kind}> has no name")
        if name in seen:
            raise RobotError(f"malformed {where}: two {kind}s are named {name!r}")
        seen.add(name)
