"""The typed result of a collision check (`CollisionReport`): the closest approach, every step
range in collision, the pairs checked and skipped; its warning lines; to and from JSON dicts.

Distances are signed, in metres: positive apart, negative in collision (minus the depth). Two
meshes in contact have no measured depth (coal reports 0): such a contact counts as a collision
with depth 0.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, fields
from typing import ClassVar

from .errors import ResultError
from .pairs import Pair

__all__ = ["CollisionReport", "CollisionSpan", "Contact", "SkippedPair"]


class _Record:
    """A frozen record that writes itself as a JSON dict and reads one back field by field,
    each field with its reader (a ResultError names the first field that is wrong)."""

    _readers: ClassVar[dict[str, Callable[[object, str], object]]] = {}
    _optional: ClassVar[dict[str, object]] = {}  # fields older files may lack, and their value

    def to_dict(self) -> dict:
        return {f.name: _plain(getattr(self, f.name)) for f in fields(self)}  # type: ignore[arg-type]

    @classmethod
    def from_dict(cls, data: object, where: str = "collisions"):
        d = _mapping(data, where, set(cls._readers), set(cls._optional))
        values = {k: d.get(k, cls._optional.get(k)) for k in cls._readers}
        return cls(**{k: read(values[k], f"{where}.{k}") for k, read in cls._readers.items()})


@dataclass(frozen=True)
class Contact(_Record):
    """One pair at one step: signed `distance` (m) at time `t` (s, grid step `step`), and the
    nearest points (world, m) on the link (`point`) and on the other body (`other_point`)."""

    pair: Pair
    distance: float
    t: float
    step: int
    point: tuple[float, float, float]
    other_point: tuple[float, float, float]

    @property
    def depth_mm(self) -> float:
        """How deep the two are into each other, in mm (0 when apart)."""
        return max(0.0, -1000.0 * self.distance)


@dataclass(frozen=True)
class CollisionSpan(_Record):
    """Consecutive steps `first_step`…`last_step` (times `start`…`end`, s) at which one pair is
    in collision, and its deepest contact there."""

    first_step: int
    last_step: int
    start: float
    end: float
    deepest: Contact

    @property
    def pair(self) -> Pair:
        return self.deepest.pair

    @property
    def warning(self) -> str:
        """`collision: link X with obstacle 2 at t = 1.23 s, 12 mm deep (1.10–1.40 s)`."""
        deep = self.deepest
        how = f"{deep.depth_mm:.0f} mm deep" if deep.distance < 0 else "in contact"
        when = f"{self.start:.2f}–{self.end:.2f} s"
        if self.first_step == self.last_step:
            when = f"t = {self.start:.2f} s only"
        return f"collision: {self.pair.label} at t = {deep.t:.2f} s, {how} ({when})"


@dataclass(frozen=True)
class SkippedPair(_Record):
    """A pair not checked, and why (alts_pin/pairs.py)."""

    pair: Pair
    reason: str


@dataclass(frozen=True)
class CollisionReport(_Record):
    """The exact check of a trajectory: `verified` False (and `note` why) when the robot has no
    collision geometry to check; `closest` the least distance over every pair and step (None
    when no pair is checked); `collisions` every step range in collision, per pair."""

    verified: bool
    note: str
    steps: int
    pairs: tuple[Pair, ...]
    skipped: tuple[SkippedPair, ...]
    closest: Contact | None
    collisions: tuple[CollisionSpan, ...]
    #: coal queries the check made (distances, hull distances, collision tests)
    exact_queries: int = 0

    @property
    def ok(self) -> bool:
        """No collision found (also True when nothing could be checked: see `verified`)."""
        return not self.collisions

    @property
    def min_clearance(self) -> float | None:
        """The least signed distance (m) over every checked pair and step."""
        return None if self.closest is None else self.closest.distance

    def warnings(self, limit: int = 5) -> list[str]:
        """One line per collision span (the deepest `limit`, then how many more), or why the
        check could not run."""
        if not self.verified:
            return [f"collisions not checked: {self.note}"]
        spans = sorted(self.collisions, key=lambda s: s.deepest.distance)
        lines = [s.warning for s in spans[:limit]]
        if len(spans) > limit:
            lines.append(f"collision: {len(spans) - limit} more step ranges in collision")
        return lines


# ---- reading back, field by field --------------------------------------------------------
def _mapping(data: object, where: str, keys: set[str], optional: set[str] = frozenset()) -> Mapping:
    if not isinstance(data, Mapping):
        raise ResultError(f"{where}: expected an object, got {type(data).__name__}")
    missing = sorted(keys - set(data) - set(optional))
    if missing:
        raise ResultError(f"{where}: missing field {missing[0]!r}")
    unknown = sorted(set(data) - keys)
    if unknown:
        raise ResultError(f"{where}: unknown field {unknown[0]!r}")
    return data


def _plain(value: object) -> object:
    if isinstance(value, (_Record, Pair)):
        return value.to_dict()
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    return value


def _number(x: object, where: str) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
        raise ResultError(f"{where}: expected a finite number, got {x!r}")
    return float(x)


def _count(x: object, where: str) -> int:
    if isinstance(x, bool) or not isinstance(x, int) or x < 0:
        raise ResultError(f"{where}: expected a whole number >= 0, got {x!r}")
    return x


def _text(x: object, where: str) -> str:
    if not isinstance(x, str):
        raise ResultError(f"{where}: expected a string, got {x!r}")
    return x


def _flag(x: object, where: str) -> bool:
    if not isinstance(x, bool):
        raise ResultError(f"{where}: expected true or false, got {x!r}")
    return x


def _point(x: object, where: str) -> tuple[float, float, float]:
    if not isinstance(x, list) or len(x) != 3:
        raise ResultError(f"{where}: expected 3 numbers, got {x!r}")
    a, b, c = (_number(v, where) for v in x)
    return (a, b, c)


def _maybe(read: Callable[[object, str], object]) -> Callable[[object, str], object]:
    return lambda x, where: None if x is None else read(x, where)


def _listed(read: Callable[[object, str], object]) -> Callable[[object, str], tuple]:
    def out(x: object, where: str) -> tuple:
        if not isinstance(x, list):
            raise ResultError(f"{where}: expected a list, got {type(x).__name__}")
        return tuple(read(v, f"{where}[{k}]") for k, v in enumerate(x))

    return out


def _pair(data: object, where: str) -> Pair:
    d = _mapping(data, where, {"link", "geometry", "other", "other_geometry", "obstacle"})
    return Pair(
        link=_text(d["link"], f"{where}.link"),
        geometry=_text(d["geometry"], f"{where}.geometry"),
        other=_text(d["other"], f"{where}.other"),
        other_geometry=_maybe(_text)(d["other_geometry"], f"{where}.other_geometry"),
        obstacle=_maybe(_count)(d["obstacle"], f"{where}.obstacle"),
    )


Contact._readers = {
    "pair": _pair,
    "distance": _number,
    "t": _number,
    "step": _count,
    "point": _point,
    "other_point": _point,
}
CollisionSpan._readers = {
    "first_step": _count,
    "last_step": _count,
    "start": _number,
    "end": _number,
    "deepest": Contact.from_dict,
}
SkippedPair._readers = {"pair": _pair, "reason": _text}
CollisionReport._readers = {
    "verified": _flag,
    "note": _text,
    "steps": _count,
    "pairs": _listed(_pair),
    "skipped": _listed(SkippedPair.from_dict),
    "closest": _maybe(Contact.from_dict),
    "collisions": _listed(CollisionSpan.from_dict),
    "exact_queries": _count,
}
CollisionReport._optional = {"exact_queries": 0}
