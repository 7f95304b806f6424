"""Signed distances of given pairs of robot capsules and obstacles over a batch of configurations,
with their gradients: exact where a pair is closer than a horizon, a cheap lower bound beyond.

A pair's bound is the distance between the two shapes' bounding balls; where it reaches the
horizon the pair is far enough that only "at least the horizon" matters (a penalty below a
margin, a broad phase), and the exact kernels of alts_pin/distance.py run only on the pairs
left. Distances in m, positive apart; gradients ∂d/∂q per planned joint value.
"""

from __future__ import annotations

import weakref
from collections.abc import Sequence

import numpy as np

from .capsules import LinkCapsule, link_capsules
from .distance import segment_box, segments_closest
from .errors import TaskError
from .kinematics import BatchKinematics
from .obstacles import Box, Capsule, Obstacle
from .pairs import Pair
from .robot import Robot

__all__ = ["CapsulePairs", "robot_capsules"]

_CHUNK = 1024  # configurations per numpy pass: the arrays stay in cache
_TINY = 1e-12

_CAPSULES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def robot_capsules(robot: Robot) -> tuple[LinkCapsule, ...]:
    """The capsules of `robot`'s collision geometry, fitted once per robot (RobotError if its
    geometry cannot be loaded)."""
    if robot not in _CAPSULES:
        _CAPSULES[robot] = link_capsules(robot.model, robot.collision_model)
    return _CAPSULES[robot]


def _columns(points: Sequence[np.ndarray]) -> np.ndarray:
    """Points as a component-first (3, 1, P) array (a batch axis of one)."""
    return np.array(points, dtype=float).reshape(-1, 3).T[:, None]


class CapsulePairs:
    """Distances of `pairs`, each (capsule index, other, Pair) with `other` a capsule index for a
    self pair or len(capsules) + k for obstacle k; exact below `horizon` (m), bounds above.

    `pairs` (the Pairs, in the order of the distances' last axis) puts the sphere and capsule
    obstacles first, then the boxes, then the self pairs, each in the order given.

    A capsule overlapping a box gets minus the depth of its axis's deepest point (less its
    radius): continuous through contact, what a penalty needs, but it can be less deep than
    the translation that separates them. `strict` gives there minus the shortest translation
    along one of the box's axes that separates them instead, a true lower bound of the signed
    distance (what a broad phase needs), not continuous at contact.
    """

    def __init__(
        self,
        kin: BatchKinematics,
        capsules: Sequence[LinkCapsule],
        obstacles: Sequence[Obstacle],
        pairs: Sequence[tuple[int, int, Pair]],
        horizon: float = np.inf,
        strict: bool = False,
    ) -> None:
        self.kin, self.horizon, self.strict = kin, float(horizon), bool(strict)
        n = len(capsules)
        a = np.array([c.a for c in capsules], dtype=float).reshape(-1, 3)
        b = np.array([c.b for c in capsules], dtype=float).reshape(-1, 3)
        r = np.array([c.radius for c in capsules], dtype=float)
        self._a, self._b, self._r = a, b, r
        self._joint = np.array([c.joint for c in capsules], dtype=int)
        self._ball = 0.5 * np.linalg.norm(b - a, axis=1) + r  # bounding ball about the middle

        def kind(j: int) -> int:  # 0 sphere / capsule obstacle, 1 box, 2 another capsule
            return 2 if j < n else int(isinstance(obstacles[j - n], Box))

        # Grouped by kind, each group's pairs contiguous: round obstacles, boxes, self pairs;
        # `order[k]` is the index in `pairs` given of the k-th pair here.
        self.order = np.array(sorted(range(len(pairs)), key=lambda k: kind(pairs[k][1])), int)
        ordered = [pairs[k] for k in self.order]
        self.triples: tuple[tuple[int, int, Pair], ...] = tuple(ordered)  # in that order
        self.pairs: tuple[Pair, ...] = tuple(p for _, _, p in ordered)
        self.first = np.array([i for i, _, _ in ordered], dtype=int)
        other = np.array([j for _, j, _ in ordered], dtype=int)
        kinds = np.array([kind(j) for j in other], dtype=int)
        self._groups = [np.flatnonzero(kinds == k) for k in range(3)]
        self.other_joint = np.where(other < n, self._joint[np.minimum(other, n - 1)], 0)
        self._other = other
        obs = [obstacles[j - n] for j in other if j >= n]  # round ones, then boxes
        rounds, boxes = obs[: self._groups[0].size], obs[self._groups[0].size :]
        ends = [o.ends if isinstance(o, Capsule) else (_centre(o), _centre(o)) for o in rounds]
        self._oa = _columns([e[0] for e in ends])[:, 0]  # (3, Pr)
        self._ob = _columns([e[1] for e in ends])[:, 0]
        self._or = np.array([o.radius for o in rounds], dtype=float)
        self._bR = np.array([o.rotation for o in boxes]).reshape(-1, 3, 3).transpose(1, 2, 0)
        self._bc = _columns([_centre(o) for o in boxes])[:, 0]  # (3, Pb)
        self._bh = 0.5 * np.array([o.size for o in boxes], dtype=float).reshape(-1, 3).T
        # Bounding balls: the capsules' about their middles, the obstacles' about their centres
        # ((3, 1, Po)); each pair's two radii summed.
        self._mid = 0.5 * (a + b)
        self._oc = _columns([_centre(o) for o in obs])
        radii = self._ball[self.first].copy()
        radii[: len(obs)] += np.array([o.bounding_radius for o in obs], dtype=float)
        radii[self._groups[2]] += self._ball[other[self._groups[2]]]
        self._radii = radii

    @property
    def size(self) -> int:
        return len(self.pairs)

    def evaluate(self, q: np.ndarray, jacobian: bool = True):
        """(distances (..., P), Jacobians (..., P, D) or None) at planned-joint values (..., D)."""
        q = np.asarray(q, dtype=float)
        D = len(self.kin.joints)
        if q.shape[-1:] != (D,) or not np.isfinite(q).all():
            raise TaskError(
                f"clearance: expected finite planned-joint values (..., {D}), got shape {q.shape}"
            )
        lead = q.shape[:-1]
        flat = q.reshape(-1, D)
        d = np.empty((len(flat), self.size))
        J = np.empty((len(flat), self.size, D)) if jacobian else None
        for s in range(0, len(flat), _CHUNK):
            part = slice(s, s + _CHUNK)
            d[part], jac = self._chunk(flat[part], jacobian)
            if J is not None:
                J[part] = jac
        return d.reshape(*lead, self.size), None if J is None else J.reshape(*lead, self.size, D)

    def _chunk(self, q: np.ndarray, jacobian: bool):
        frames = self.kin.placements(q)
        centres = frames.points(self._joint, self._mid)  # (3, B, S)
        P, self_ = self.size, self._groups[2]
        # The bound everywhere: the bounding balls' distance (centres x1, x2, normal n).
        x1 = centres[:, :, self.first]
        x2 = np.empty_like(x1)
        x2[:, :, : P - self_.size] = self._oc
        x2[:, :, self_] = centres[:, :, self._other[self_]]
        d, n = _apart(x1, x2, self._radii, normal=jacobian)
        near = d < self.horizon
        ends = self._ends(frames, near.mean() if near.size else 0.0)
        for group, kernel in zip(self._groups, (self._round, self._box, self._self), strict=True):
            hit = np.flatnonzero(near[:, group].ravel())
            if not hit.size:
                continue
            bi, k = np.divmod(hit, group.size)  # configuration, position in the group
            cols = group[k]
            a1, b1 = ends(self.first[cols], bi)
            dd, nn, p1, p2 = kernel(a1, b1, ends, bi, cols, k)
            d[bi, cols] = dd
            if jacobian:
                n[:, bi, cols], x1[:, bi, cols], x2[:, bi, cols] = nn, p1, p2
        if not jacobian:
            return d, None
        J = self.kin.distance_gradient(frames, x1, self._joint[self.first], n)
        if self_.size:
            J[:, self_] -= self.kin.distance_gradient(
                frames, x2[:, :, self_], self.other_joint[self_], n[:, :, self_]
            )
        return d, J

    def _ends(self, frames, share: float):
        """ends(capsules (m,), configurations (m,)) -> the capsules' ends a, b (3, m) there:
        gathered from all of them where most pairs are near, else computed one by one."""
        if share > 0.2:
            a, b = frames.points(self._joint, self._a), frames.points(self._joint, self._b)
            return lambda i, bi: (a[:, bi, i], b[:, bi, i])
        return lambda i, bi: (
            frames.points_at(self._joint[i], self._a[i], bi),
            frames.points_at(self._joint[i], self._b[i], bi),
        )

    # Exact kernels on the near elements, (3, m) arrays: (d, n, point on 1, point on 2).
    def _round(self, a1, b1, ends, bi, cols, k):
        p1, p2 = segments_closest(a1, b1, self._oa[:, k], self._ob[:, k])
        d, n = _apart(p1, p2, self._r[self.first[cols]] + self._or[k])
        return d, n, p1, p2

    def _box(self, a1, b1, ends, bi, cols, k):
        R, c, h = self._bR[:, :, k], self._bc[:, k], self._bh[:, k]
        point, sdf, grad = segment_box(a1, b1, R, c, h)
        r = self._r[self.first[cols]]
        d = sdf - r
        if self.strict:  # in overlap, a bound of the separating depth instead (see the class)
            d = np.where(d > 0, d, np.minimum(d, -slab_depth(a1, b1, r, R, c, h)))
        return d, grad, point, point - grad * sdf

    def _self(self, a1, b1, ends, bi, cols, k):
        j = self._other[cols]
        a2, b2 = ends(j, bi)
        p1, p2 = segments_closest(a1, b1, a2, b2)
        d, n = _apart(p1, p2, self._r[self.first[cols]] + self._r[j])
        return d, n, p1, p2


def slab_depth(a, b, r, rotation, centre, half) -> np.ndarray:
    """The shortest translation along one of a box's axes that takes the capsule a–b (3, m),
    radius r (m,), out of it: at least the depth of their overlap (a separating-axis bound)."""
    la = np.einsum("ji...,j...->i...", rotation, a - centre)
    lb = np.einsum("ji...,j...->i...", rotation, b - centre)
    lo, hi = np.minimum(la, lb) - r, np.maximum(la, lb) + r
    return np.minimum(half - lo, hi + half).min(axis=0)


def _centre(o: Obstacle) -> np.ndarray:
    return np.array(o.position, dtype=float)


def _apart(p1: np.ndarray, p2: np.ndarray, radii: np.ndarray, normal: bool = True):
    """Signed distance and unit normal (3, ...), from the second shape to the first, of two
    round shapes whose axes' closest points are p1, p2 (3, ...); where the axes meet, x. The
    normal is None unless asked."""
    v = p1 - p2
    length = np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    if not normal:
        return length - radii, None
    apart = length > _TINY
    n = v / np.where(apart, length, 1.0)
    n[0] = np.where(apart, n[0], 1.0)
    return length - radii, n
