"""The meshes a URDF names: found as Pinocchio finds them, checked before any is read, and a
failure to load one said with its name and the reason.

Pinocchio (`retrieveResourcePath`) resolves `package://P/x` and `model://P/x` as the first
existing `DIR/P/x`, a relative path as the first existing `DIR/path`, `file://x` and absolute
paths as they are; DIR runs over the package folders given, then ROS_PACKAGE_PATH and
AMENT_PREFIX_PATH's share folders. Here the same search also takes the folder above an ancestor
of the URDF named like the package (where such packages live). Each mesh must then be a regular
file (a FIFO or a device would hang the mesh loader), within a size bound, and all of them
within a total bound.
"""

from __future__ import annotations

import os
import stat
from dataclasses import dataclass
from pathlib import Path

from defusedxml.ElementTree import fromstring

from .errors import RobotError
from .files import file_kind

__all__ = ["MAX_MESHES", "MAX_MESHES_BYTES", "MAX_MESH_BYTES", "MeshRef", "check", "references"]

#: The largest mesh file read, the most meshes and their total size (what a page can hold and
#: the viewer can load: example-robot-data's largest robot has ~200 MB of meshes).
MAX_MESH_BYTES = 256 * 2**20
MAX_MESHES = 2_000
MAX_MESHES_BYTES = 1024 * 2**20
_SCHEMES = ("package://", "model://")


@dataclass(frozen=True)
class MeshRef:
    """A `<mesh filename>` of a link's visual or collision geometry."""

    link: str
    filename: str


def references(urdf_text: str | None, visual: bool = True) -> list[MeshRef]:
    """The meshes of the links' `<visual>` (or `<collision>`) elements, in document order."""
    if not urdf_text:
        return []
    tag = "visual" if visual else "collision"
    root = fromstring(urdf_text, forbid_dtd=True)
    return [
        MeshRef(link.get("name", "?"), mesh.get("filename", ""))
        for link in root.iter("link")
        for part in link.iter(tag)
        for mesh in part.iter("mesh")
    ]


def search_dirs(package_dirs: tuple[str, ...], urdf: Path | None, refs: list[MeshRef]) -> list[str]:
    """The folders a mesh is looked for in: the package folders, those above an ancestor of the
    URDF named like a referenced package, then ROS's (as Pinocchio appends them)."""
    dirs = list(package_dirs)
    packages = {r.filename.split("://", 1)[1].split("/", 1)[0] for r in refs if _scheme(r)}
    if urdf is not None:
        for parent in Path(urdf).parents:
            if parent.name in packages:
                dirs.append(str(parent.parent))
    for entry in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep):
        dirs.append(entry)
    for entry in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        dirs.append(os.path.join(entry, "share") if entry else "")
    return list(dict.fromkeys(d for d in dirs if d))


def _scheme(ref: MeshRef) -> bool:
    return ref.filename.startswith(_SCHEMES)


def resolve(filename: str, dirs: list[str]) -> str | None:
    """The file Pinocchio reads for `filename`, or None where it would find none."""
    if filename.startswith(_SCHEMES):
        rest = filename.split("://", 1)[1]
        return next((p for d in dirs if os.path.exists(p := f"{d}/{rest}")), None)
    if filename.startswith("file://"):
        return filename[len("file://") :]
    if "://" in filename:
        raise ValueError(filename.split("://", 1)[0])
    if os.path.isabs(filename):
        return filename
    return next((p for d in dirs if os.path.exists(p := f"{d}/{filename}")), None)


def check(refs: list[MeshRef], dirs: list[str], robot: str) -> dict[str, MeshRef]:
    """Every mesh found, a regular file within MAX_MESH_BYTES, all within MAX_MESHES and
    MAX_MESHES_BYTES; {file read: its reference}. RobotError names the mesh and the fault."""
    if len(refs) > MAX_MESHES:
        raise RobotError(f"{robot}: the URDF names {len(refs)} meshes; at most {MAX_MESHES}")
    files: dict[str, MeshRef] = {}
    total = 0
    for ref in refs:
        what = f"{robot}: mesh {ref.filename!r} of link {ref.link!r}"
        try:
            path = resolve(ref.filename, dirs)
        except ValueError as exc:
            raise RobotError(
                f"{what}: scheme {exc}:// is not read (package://, model://, file:// or a path)"
            ) from None
        if path is None:
            looked = ", ".join(dirs) or "no folder"
            raise RobotError(
                f"{what} not found (looked in {looked}); give the folder that package:// URIs "
                "resolve against (--package-dir DIR, or load_robot(..., package_dirs=[DIR]))"
            )
        try:
            info = os.stat(path)
        except OSError as exc:
            raise RobotError(f"{what}: cannot read {path}: {exc.strerror or exc}") from None
        if not stat.S_ISREG(info.st_mode):
            raise RobotError(f"{what}: {path} is {file_kind(info.st_mode)}, not a mesh file")
        if info.st_size > MAX_MESH_BYTES:
            raise RobotError(
                f"{what}: {path} has {info.st_size:,} bytes; a mesh may have {MAX_MESH_BYTES:,}"
            )
        if path not in files:
            total += info.st_size
        files[path] = ref
    if total > MAX_MESHES_BYTES:
        raise RobotError(
            f"{robot}: its meshes hold {total:,} bytes; at most {MAX_MESHES_BYTES:,} are loaded"
        )
    return files


def failure(
    robot: str, exc: BaseException, urdfdom: str, refs: list[MeshRef], files: dict[str, MeshRef]
) -> RobotError:
    """The error of a geometry that did not load: the mesh (found in the loader's message, else
    by loading each alone) and the loader's reason."""
    text = str(exc)
    first = text.strip().splitlines()[0] if text.strip() else ""
    reason = _reason(text) or urdfdom or first
    culprit = next((ref for path, ref in files.items() if path in text), None)
    if culprit is None:
        culprit, alone = _first_bad(files)
        reason = alone or reason
    if culprit is None:
        return RobotError(f"cannot load the geometry of {robot}: {reason or 'no reason given'}")
    return RobotError(
        f"cannot load the geometry of {robot}: mesh {culprit.filename!r} of link "
        f"{culprit.link!r}: {reason or 'the mesh loader gave no reason'}"
    )


def _reason(text: str) -> str:
    """The loader's own words: what follows `message:` in coal's error text, on one line."""
    if "message:" not in text:
        return ""
    body = text.split("message:", 1)[1].split("Hint:", 1)[0]  # its hint is about folders
    return " ".join(line.strip() for line in body.splitlines() if line.strip())


def _first_bad(files: dict[str, MeshRef]) -> tuple[MeshRef | None, str]:
    """The first mesh that the loader refuses on its own, and why."""
    try:
        import coal
    except ImportError:
        return None, ""
    for path, ref in files.items():
        try:
            coal.MeshLoader().load(path)
        except (ValueError, RuntimeError) as exc:
            return ref, _reason(str(exc)) or str(exc).strip()
    return None, ""
