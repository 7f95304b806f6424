"""The typed result of a collision check (`CollisionReport`): the closest approach, every step
range in collision, the pairs checked and skipped; its warning lines; to and from JSON dicts.

Distances are signed, in metres: positive apart, negative in collision (minus the depth). Two
meshes in contact have no measured depth (coal reports 0): such a contact counts as a collision
with depth 0.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields

from .errors import ResultError
from .pairs import Pair

__all__ = ["CollisionReport", "CollisionSpan", "Contact", "SkippedPair"]


@dataclass(frozen=True)
class Contact:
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

    def to_dict(self) -> dict:
        return {
            "pair": self.pair.to_dict(),
            "distance": self.distance,
            "t": self.t,
            "step": self.step,
            "point": list(self.point),
            "other_point": list(self.other_point),
        }

    @classmethod
    def from_dict(cls, data: object, where: str) -> Contact:
        d = _mapping(data, where, {f.name for f in fields(cls)})
        return cls(
            pair=_pair(d["pair"], f"{where}.pair"),
            distance=_number(d["distance"], f"{where}.distance"),
            t=_number(d["t"], f"{where}.t"),
            step=_count(d["step"], f"{where}.step"),
            point=_point(d["point"], f"{where}.point"),
            other_point=_point(d["other_point"], f"{where}.other_point"),
        )


@dataclass(frozen=True)
class CollisionSpan:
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
        when = (
            f"t = {self.start:.2f} s"
            if self.first_step == self.last_step
            else (f"{self.start:.2f}–{self.end:.2f} s")
        )
        return f"collision: {self.pair.label} at t = {deep.t:.2f} s, {how} ({when})"

    def to_dict(self) -> dict:
        return {
            "first_step": self.first_step,
            "last_step": self.last_step,
            "start": self.start,
            "end": self.end,
            "deepest": self.deepest.to_dict(),
        }

    @classmethod
    def from_dict(cls, data: object, where: str) -> CollisionSpan:
        d = _mapping(data, where, {f.name for f in fields(cls)})
        return cls(
            first_step=_count(d["first_step"], f"{where}.first_step"),
            last_step=_count(d["last_step"], f"{where}.last_step"),
            start=_number(d["start"], f"{where}.start"),
            end=_number(d["end"], f"{where}.end"),
            deepest=Contact.from_dict(d["deepest"], f"{where}.deepest"),
        )


@dataclass(frozen=True)
class SkippedPair:
    """A pair not checked, and why (alts_pin/pairs.py)."""

    pair: Pair
    reason: str

    def to_dict(self) -> dict:
        return {"pair": self.pair.to_dict(), "reason": self.reason}

    @classmethod
    def from_dict(cls, data: object, where: str) -> SkippedPair:
        d = _mapping(data, where, {"pair", "reason"})
        return cls(_pair(d["pair"], f"{where}.pair"), _text(d["reason"], f"{where}.reason"))


@dataclass(frozen=True)
class CollisionReport:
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
    #: exact distance computations the check made (the broad phase skipped the others)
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

    def to_dict(self) -> dict:
        return {
            "verified": self.verified,
            "note": self.note,
            "steps": self.steps,
            "pairs": [p.to_dict() for p in self.pairs],
            "skipped": [s.to_dict() for s in self.skipped],
            "closest": None if self.closest is None else self.closest.to_dict(),
            "collisions": [c.to_dict() for c in self.collisions],
            "exact_queries": self.exact_queries,
        }

    @classmethod
    def from_dict(cls, data: object, where: str = "collisions") -> CollisionReport:
        """The report of `to_dict`; ResultError naming the field that is missing or wrong."""
        d = _mapping(data, where, {f.name for f in fields(cls)}, optional={"exact_queries"})
        verified = d["verified"]
        if not isinstance(verified, bool):
            raise ResultError(f"{where}.verified: expected true or false, got {verified!r}")
        closest = d["closest"]
        return cls(
            verified=verified,
            note=_text(d["note"], f"{where}.note"),
            steps=_count(d["steps"], f"{where}.steps"),
            pairs=tuple(_pair(p, f"{where}.pairs[{k}]") for k, p in _items(d, "pairs", where)),
            skipped=tuple(
                SkippedPair.from_dict(s, f"{where}.skipped[{k}]")
                for k, s in _items(d, "skipped", where)
            ),
            closest=None if closest is None else Contact.from_dict(closest, f"{where}.closest"),
            collisions=tuple(
                CollisionSpan.from_dict(c, f"{where}.collisions[{k}]")
                for k, c in _items(d, "collisions", where)
            ),
            exact_queries=_count(d.get("exact_queries", 0), f"{where}.exact_queries"),
        )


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


def _items(d: Mapping, key: str, where: str) -> list[tuple[int, object]]:
    value = d[key]
    if not isinstance(value, list):
        raise ResultError(f"{where}.{key}: expected a list, got {type(value).__name__}")
    return list(enumerate(value))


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


def _point(x: object, where: str) -> tuple[float, float, float]:
    if not isinstance(x, list) or len(x) != 3:
        raise ResultError(f"{where}: expected 3 numbers, got {x!r}")
    a, b, c = (_number(v, where) for v in x)
    return (a, b, c)


def _pair(data: object, where: str) -> Pair:
    d = _mapping(data, where, {"link", "geometry", "other", "other_geometry", "obstacle"})
    obstacle = d["obstacle"]
    if obstacle is not None:
        obstacle = _count(obstacle, f"{where}.obstacle")
    other_geometry = d["other_geometry"]
    if other_geometry is not None:
        other_geometry = _text(other_geometry, f"{where}.other_geometry")
    return Pair(
        link=_text(d["link"], f"{where}.link"),
        geometry=_text(d["geometry"], f"{where}.geometry"),
        other=_text(d["other"], f"{where}.other"),
        other_geometry=other_geometry,
        obstacle=obstacle,
    )
