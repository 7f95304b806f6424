"""Which pairs a clearance or a collision check looks at, SRDF-style, and how they are named.

A pair is a geometry object of the robot against an obstacle, or against another geometry
object of the robot (self-collision). Skipped, each with its reason:

- `no relative motion`: no planned joint (nor a joint that follows one) lies between the two
  (a link fixed to the base against an obstacle, two links moved only together): the distance
  is the same at every step;
- `adjacent`: two links joined by one joint (or on the same joint): they touch by design;
- `in contact at the reference posture`: the two are in contact where the robot is held (the
  held joint values, planned joints at their `q_fixed` value too), as an SRDF's
  `disable_collisions` of pairs "in collision by default". Each user measures this on its own
  shapes: the exact check on the collision geometry (distance ≤ 0), the clearance on its
  capsules, which hold the geometry with room to spare, within its margin (its penalty would
  charge the robot's own resting shape);
- `out of reach`: a link that the planned joints cannot bring within the margin of the obstacle
  (the clearance only: its penalty would be zero at every configuration).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from .capsules import LinkCapsule
from .kinematics import BatchKinematics

__all__ = ["Pair", "candidate_pairs", "keep_apart"]

ADJACENT = "adjacent"
STATIC = "no relative motion"
CONTACT = "in contact at the reference posture"
REACH = "out of reach"


@dataclass(frozen=True)
class Pair:
    """A checked pair: the robot's `geometry` (of `link`) against an obstacle (`obstacle`, its
    index in the obstacles given, 0-based; `other` its label) or, for self-collision
    (`obstacle` None), against the geometry `other_geometry` of the link `other`."""

    link: str
    geometry: str
    other: str
    other_geometry: str | None = None
    obstacle: int | None = None

    @property
    def is_self(self) -> bool:
        return self.obstacle is None

    @property
    def label(self) -> str:
        """`link wrist_3_link with obstacle 2` or `link forearm_link with link base_link`."""
        other = f"link {self.other}" if self.is_self else self.other
        return f"link {self.link} with {other}"

    def to_dict(self) -> dict:
        return {
            "link": self.link,
            "geometry": self.geometry,
            "other": self.other,
            "other_geometry": self.other_geometry,
            "obstacle": self.obstacle,
        }


def candidate_pairs(
    kin: BatchKinematics,
    bodies: Sequence[LinkCapsule],
    obstacle_labels: Sequence[str],
    self_collision: bool,
) -> tuple[list[tuple[int, int, Pair]], list[tuple[Pair, str]]]:
    """Pairs by structure alone: ([(body, other, Pair)], [(Pair, reason)] skipped).

    `bodies` are the robot's geometry objects (link, geometry name, carrying joint), in
    Pinocchio's order; `other` is a body index for a self pair, or len(bodies) + k for
    obstacle k.
    """
    kept: list[tuple[int, int, Pair]] = []
    skipped: list[tuple[Pair, str]] = []
    n = len(bodies)
    for i, b in enumerate(bodies):
        for k, label in enumerate(obstacle_labels):
            pair = Pair(b.link, b.geometry, label, None, k)
            if _moves(kin, b.joint, 0):
                kept.append((i, n + k, pair))
            else:
                skipped.append((pair, STATIC))
    if not self_collision:
        return kept, skipped
    for i, a in enumerate(bodies):
        for j in range(i + 1, n):
            b = bodies[j]
            pair = Pair(a.link, a.geometry, b.link, b.geometry)
            if not _moves(kin, a.joint, b.joint):
                skipped.append((pair, STATIC))
            elif _adjacent(kin, a.joint, b.joint):
                skipped.append((pair, ADJACENT))
            else:
                kept.append((i, j, pair))
    return kept, skipped


def keep_apart(
    kept: list[tuple[int, int, Pair]],
    skipped: list[tuple[Pair, str]],
    distance_at_reference: Callable[[list[tuple[int, int, Pair]]], np.ndarray],
    within: float = 0.0,
) -> list[tuple[int, int, Pair]]:
    """The self pairs of `kept` farther apart than `within` (m) at the reference posture, as
    `distance_at_reference` measures them on the caller's shapes; the others go to `skipped`."""
    own = [p for p in kept if p[2].is_self]
    if not own:
        return kept
    d = np.asarray(distance_at_reference(own), dtype=float)
    touching = {id(p) for p, dist in zip(own, d, strict=True) if dist <= within}
    why = CONTACT if within == 0 else f"{CONTACT} (closer than {1000 * within:g} mm)"
    skipped.extend((p[2], why) for p in own if id(p) in touching)
    return [p for p in kept if id(p) not in touching]


def _moves(kin: BatchKinematics, ja: int, jb: int) -> bool:
    """Whether a planned joint (or one that follows it) lies on the path between two joints."""
    path = kin.support[ja] ^ kin.support[jb]
    return bool(np.any(path & kin.driven))


def _adjacent(kin: BatchKinematics, ja: int, jb: int) -> bool:
    return ja == jb or kin.parents[ja] == jb or kin.parents[jb] == ja
