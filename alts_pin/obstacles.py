"""Obstacles of a task: spheres, boxes and capsules fixed in the world, as data.

Text form (the command line), numbers in m and rad, world frame, comma-separated:

    sphere:x,y,z,radius
    box:x,y,z,sx,sy,sz[,roll,pitch,yaw]              sx, sy, sz: full side lengths
    capsule:x,y,z,radius,length[,roll,pitch,yaw]     length: between the two cap centres

optionally named, `table=box:0.5,0,-0.01,1,1,0.02`. x, y, z is the shape's centre; roll, pitch,
yaw turn it as Pinocchio's `rpy.rpyToMatrix` reads them (R = Rz(yaw)·Ry(pitch)·Rx(roll)); a
capsule's axis is the z axis of that frame (as URDF cylinders and coal's capsules). The dict form
(task files, JSON results) holds the same numbers by name: `{"kind": "box", "position": [...],
"size": [...], "rpy": [...], "name": "table"}`; `to_dict` / `obstacle_from_dict` round-trip.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from typing import ClassVar

import numpy as np
import pinocchio as pin

from .errors import TaskError

__all__ = [
    "Box",
    "Capsule",
    "Obstacle",
    "Sphere",
    "obstacle_from_dict",
    "obstacle_label",
    "obstacles_from_dicts",
    "parse_obstacle",
]

_ZERO = (0.0, 0.0, 0.0)


def _triple(value: object, what: str) -> tuple[float, float, float]:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise TaskError(f"{what}: expected 3 numbers, got {value!r}") from None
    if arr.shape != (3,) or not np.isfinite(arr).all():
        raise TaskError(f"{what}: expected 3 finite numbers, got {value!r}")
    return (float(arr[0]), float(arr[1]), float(arr[2]))


def _length(value: object, what: str, *, zero: bool = False) -> float:
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise TaskError(f"{what}: expected a number of metres, got {value!r}") from None
    if not math.isfinite(x) or x < 0 or (x == 0 and not zero):
        need = "zero or positive" if zero else "positive"
        raise TaskError(f"{what}: must be {need} and finite (m), got {value!r}")
    return x


@dataclass(frozen=True)
class _Shape:
    """What every obstacle has: a centre (m), an orientation (roll, pitch, yaw, rad), a name."""

    kind: ClassVar[str] = ""
    #: the numbers of the text form after x, y, z, by field name (rpy last, optional)
    sizes: ClassVar[tuple[str, ...]] = ()

    position: tuple[float, float, float]
    name: str | None = field(default=None, kw_only=True)
    rpy: tuple[float, float, float] = field(default=_ZERO, kw_only=True)

    def __post_init__(self) -> None:
        what = f"{self.kind} {self.name}" if self.name else self.kind
        object.__setattr__(self, "position", _triple(self.position, f"{what} position"))
        object.__setattr__(self, "rpy", _triple(self.rpy, f"{what} roll, pitch, yaw"))
        if self.name is not None and (not isinstance(self.name, str) or not self.name.strip()):
            raise TaskError(f"{self.kind}: a name must be a non-empty string, got {self.name!r}")

    @property
    def rotation(self) -> np.ndarray:
        """The obstacle frame's rotation (3, 3) in the world: Rz(yaw)·Ry(pitch)·Rx(roll)."""
        return np.array(pin.rpy.rpyToMatrix(*self.rpy))

    @property
    def placement(self) -> pin.SE3:
        """The obstacle frame in the world (its centre and rotation)."""
        return pin.SE3(self.rotation, np.array(self.position))

    def to_dict(self) -> dict:
        """The dict form (JSON-ready): kind, position, sizes by name, rpy, and name if any."""
        out: dict = {"kind": self.kind, "position": list(self.position)}
        out.update({k: _plain(getattr(self, k)) for k in self.sizes})
        if self.kind != "sphere":
            out["rpy"] = list(self.rpy)
        if self.name is not None:
            out["name"] = self.name
        return out

    def spec(self) -> str:
        """The text form, read back by `parse_obstacle` to the same obstacle."""
        nums = [*self.position]
        for k in self.sizes:
            v = getattr(self, k)
            nums += list(v) if isinstance(v, tuple) else [v]
        if self.kind != "sphere" and self.rpy != _ZERO:
            nums += list(self.rpy)
        body = f"{self.kind}:{','.join(repr(float(x)) for x in nums)}"
        return f"{self.name}={body}" if self.name else body


@dataclass(frozen=True)
class Sphere(_Shape):
    """A ball of `radius` m centred at `position`."""

    kind: ClassVar[str] = "sphere"
    sizes: ClassVar[tuple[str, ...]] = ("radius",)
    radius: float

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "radius", _length(self.radius, "sphere radius"))
        if self.rpy != _ZERO:
            raise TaskError("a sphere has no orientation: give sphere:x,y,z,radius")

    def geometry(self):
        """The coal shape (in the obstacle frame)."""
        import coal

        return coal.Sphere(self.radius)

    @property
    def bounding_radius(self) -> float:
        """Radius (m) of the smallest ball about `position` that holds the obstacle."""
        return self.radius

    @property
    def inradius(self) -> float:
        """Radius (m) of the largest ball about `position` inside the obstacle."""
        return self.radius


@dataclass(frozen=True)
class Box(_Shape):
    """A box of full side lengths `size` (m) along its frame's x, y, z, centred at `position`."""

    kind: ClassVar[str] = "box"
    sizes: ClassVar[tuple[str, ...]] = ("size",)
    size: tuple[float, float, float]

    def __post_init__(self) -> None:
        super().__post_init__()
        size = _triple(self.size, "box size")
        for axis, s in zip("xyz", size, strict=True):
            _length(s, f"box size along {axis}")
        object.__setattr__(self, "size", size)

    def geometry(self):
        import coal

        return coal.Box(*self.size)

    @property
    def bounding_radius(self) -> float:
        return 0.5 * float(np.linalg.norm(self.size))

    @property
    def inradius(self) -> float:
        return 0.5 * min(self.size)


@dataclass(frozen=True)
class Capsule(_Shape):
    """The points within `radius` m of a segment of `length` m along the frame's z axis,
    centred at `position` (a sphere when `length` is 0)."""

    kind: ClassVar[str] = "capsule"
    sizes: ClassVar[tuple[str, ...]] = ("radius", "length")
    radius: float
    length: float

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "radius", _length(self.radius, "capsule radius"))
        object.__setattr__(self, "length", _length(self.length, "capsule length", zero=True))

    def geometry(self):
        import coal

        return coal.Capsule(self.radius, self.length)

    @property
    def bounding_radius(self) -> float:
        return self.radius + 0.5 * self.length

    @property
    def inradius(self) -> float:
        return self.radius

    @property
    def ends(self) -> tuple[np.ndarray, np.ndarray]:
        """The two cap centres (3,) in the world."""
        half = 0.5 * self.length * self.rotation[:, 2]
        c = np.array(self.position)
        return c - half, c + half


Obstacle = Sphere | Box | Capsule
KINDS: dict[str, type] = {"sphere": Sphere, "box": Box, "capsule": Capsule}
_FORMS = {
    "sphere": "sphere:x,y,z,radius (4 numbers)",
    "box": "box:x,y,z,sx,sy,sz[,roll,pitch,yaw] (6 or 9 numbers)",
    "capsule": "capsule:x,y,z,radius,length[,roll,pitch,yaw] (5 or 8 numbers)",
}


def obstacle_label(obstacle: Obstacle, index: int) -> str:
    """How reports name the `index`-th obstacle (0-based): `obstacle 2` or `obstacle 2 (table)`."""
    return f"obstacle {index + 1}" + (f" ({obstacle.name})" if obstacle.name else "")


def parse_obstacle(text: str) -> Obstacle:
    """An obstacle from its text form (module docstring); TaskError saying the expected form."""
    raw = str(text).strip()
    name, _, body = raw.rpartition("=") if "=" in raw else ("", "", raw)
    kind, sep, numbers = body.partition(":")
    kind = kind.strip().lower()
    if not sep or kind not in KINDS:
        raise TaskError(
            f"obstacle {raw!r}: expected KIND:NUMBERS with KIND sphere, box or capsule, e.g. "
            "sphere:0.4,0,0.3,0.05"
        )
    values = []
    for item in numbers.split(","):
        try:
            x = float(item)
        except ValueError:
            raise TaskError(f"obstacle {raw!r}: {item.strip()!r} is not a number") from None
        if not math.isfinite(x):
            raise TaskError(f"obstacle {raw!r}: {item.strip()!r} is not a finite number")
        values.append(x)
    cls = KINDS[kind]
    n_sizes = sum(_width(k) for k in cls.sizes)
    counts = (3 + n_sizes,) if kind == "sphere" else (3 + n_sizes, 6 + n_sizes)
    if len(values) not in counts:
        raise TaskError(f"obstacle {raw!r}: expected {_FORMS[kind]}, got {len(values)}")
    kwargs: dict = {"position": values[:3], "name": name.strip() or None}
    at = 3
    for k in cls.sizes:
        width = _width(k)
        kwargs[k] = values[at : at + width] if width == 3 else values[at]
        at += width
    if len(values) > at:
        kwargs["rpy"] = values[at:]
    try:
        return cls(**kwargs)
    except TaskError as exc:
        raise TaskError(f"obstacle {raw!r}: {exc}") from None


def obstacle_from_dict(data: Mapping, where: str = "obstacle") -> Obstacle:
    """An obstacle from its dict form; TaskError naming `where` and the bad or unknown key."""
    if not isinstance(data, Mapping):
        raise TaskError(f"{where}: expected a table with a kind, got {data!r}")
    kind = data.get("kind")
    if kind not in KINDS:
        raise TaskError(f"{where}: kind must be sphere, box or capsule, got {kind!r}")
    cls = KINDS[kind]
    allowed = ["kind", *(f.name for f in fields(cls))]
    if kind == "sphere":
        allowed.remove("rpy")
    for key in data:
        if key not in allowed:
            raise TaskError(
                f"{where}: unknown key {key!r} for a {kind} (keys: {', '.join(allowed)})"
            )
    missing = [k for k in ("position", *cls.sizes) if k not in data]
    if missing:
        raise TaskError(f"{where}: a {kind} needs {', '.join(missing)}")
    try:
        return cls(**{k: v for k, v in data.items() if k != "kind"})
    except TaskError as exc:
        raise TaskError(f"{where}: {exc}") from None


def obstacles_from_dicts(items: Sequence[Mapping]) -> tuple[Obstacle, ...]:
    """Every obstacle of a list of dicts (a task file's or a result's), numbered in errors."""
    if isinstance(items, (str, bytes, Mapping)) or not isinstance(items, Sequence):
        raise TaskError(f"obstacles: expected a list of tables, got {items!r}")
    return tuple(obstacle_from_dict(d, f"obstacle {k}") for k, d in enumerate(items, 1))


def _width(size: str) -> int:
    """How many numbers a size field takes in the text form (a box's size is 3)."""
    return 3 if size == "size" else 1


def _plain(value: object) -> object:
    return list(value) if isinstance(value, tuple) else value
