"""The exact collision check of a trajectory on the robot's collision geometry (coal through
Pinocchio, meshes as the URDF gives them), against the obstacles and itself, at every step.

Broad phase: the capsules around each geometry object (alts_pin/capsules.py) give, for every
pair and step at once, a lower bound of the exact distance (batched numpy). Narrow phase
(alts_pin/collision_scene.py): coal's collision test wherever that bound is ≤ 0 (a collision is
possible); coal's distance (`pinocchio.computeDistance`, what `computeDistances` runs per pair)
in increasing order of the bound while it stays below the least distance found, a mesh's only
where its convex hull's distance (a tighter bound, cheap) is below it too. So the closest
approach and every step in collision are those of all pairs at all steps, exactly.

coal's meshes are surfaces: an obstacle wholly inside a link's mesh touches no triangle and
reads as apart there. Where a hull overlaps an obstacle that no triangle touches, the check asks
whether the mesh winds around the obstacle's centre (a closed mesh), and reports such an
obstacle as a collision at least as deep as its gap to the surface plus its inner diameter.

Not promised: anything between two grid steps (no continuous collision check); a mesh wholly
inside another (self-collision) between steps.
"""

from __future__ import annotations

import heapq
from collections.abc import Sequence

import numpy as np

from .collision_report import CollisionReport, CollisionSpan, Contact, SkippedPair
from .collision_scene import CollisionScene
from .errors import RobotError, TaskError
from .kinematics import BatchKinematics
from .obstacles import Obstacle, obstacle_label
from .pairs import Pair, candidate_pairs, keep_apart
from .proximity import CapsulePairs, robot_capsules
from .robot import Robot

__all__ = ["check_collisions"]

_SLACK = 1e-9  # m: rounding between the numpy bound and coal's distance


def check_collisions(
    robot: Robot,
    joints: Sequence[str],
    t: object,
    q: object,
    q_fixed: object = None,
    obstacles: Sequence[Obstacle] = (),
    *,
    self_collision: bool = True,
) -> CollisionReport:
    """Check the trajectory q (N+1, D) of the planned `joints` on the time grid t (N+1,) s, the
    other joints held at `q_fixed` (nq), against `obstacles` and (`self_collision`) the robot
    itself, with the pairs of alts_pin/pairs.py (contact at the held posture measured on the
    collision geometry)."""
    t, q = _trajectory(t, q, len(joints))
    obstacles = tuple(obstacles)
    try:
        geometry = robot.collision_model
    except RobotError as exc:
        return _unverified(f"{exc}", len(t))
    if geometry.ngeoms == 0:
        return _unverified(f"{robot.name} has no collision geometry in its URDF", len(t))
    kin = BatchKinematics(robot, joints, q_fixed)
    capsules = robot_capsules(robot)
    labels = [obstacle_label(o, k) for k, o in enumerate(obstacles)]
    kept, skipped = candidate_pairs(kin, capsules, labels, self_collision)
    scene = CollisionScene(robot, kin, geometry, obstacles, kept)
    kept = keep_apart(kept, skipped, scene.at_reference)
    scene.keep(kept)
    scene.trajectory(q)
    capsule_pairs = CapsulePairs(kin, capsules, obstacles, kept, strict=True)
    bound = np.full((len(t), len(kept)), np.inf)
    if kept:
        bound[:, capsule_pairs.order] = capsule_pairs.evaluate(q, jacobian=False)[0]
    exact, colliding, queries = _narrow_phase(scene, bound)
    pairs = tuple(p for _, _, p in kept)
    return CollisionReport(
        verified=True,
        note="" if pairs else "no pair to check",
        steps=len(t),
        pairs=pairs,
        skipped=tuple(SkippedPair(p, why) for p, why in skipped),
        closest=_closest(exact, pairs, t),
        collisions=_spans(exact, colliding, pairs, t),
        exact_queries=queries,
    )


def _narrow_phase(scene: CollisionScene, bound: np.ndarray):
    """Exact distances {(step, pair): (d, p1, p2)}, the set of (step, pair) in collision, and
    how many coal queries that took.

    Where the capsule bound is ≤ 0, a collision test (after the hull's distance, if the pair
    holds a mesh: a hull apart clears it); then best-first search for the least distance (the
    closest approach, also the deepest collision), over all steps and within each collision
    span: the (step, pair) of least known bound is refined — capsule, then hull, then exact —
    until an exact distance is the least."""
    exact: dict = {}
    hull: dict = {}

    def distance(step: int, k: int) -> float:
        if (step, k) not in exact:
            exact[step, k] = scene.distance(step, k)
        return exact[step, k][0]

    def hull_distance(step: int, k: int) -> float:
        if (step, k) not in hull:
            hull[step, k] = scene.distance(step, k, hull=True)[0]
        return hull[step, k]

    colliding = set()
    steps, pairs = np.nonzero(bound <= _SLACK)
    tests = 0
    for step, k in zip(steps.tolist(), pairs.tolist(), strict=True):  # by step: placed once
        if scene.is_mesh(k) and hull_distance(step, k) > 0.0:
            continue
        tests += 1
        if scene.collides(step, k):
            colliding.add((step, k))
            continue
        inside = scene.swallows(step, k)
        if inside is not None:  # an obstacle wholly inside a link's mesh
            colliding.add((step, k))
            distance(step, k)
            exact[step, k] = (inside, *exact[step, k][1:])
    width, flat = bound.shape[1], bound.ravel()
    if np.isfinite(flat).any():
        # The exact distance where the bound is least bounds the answer from above: only the
        # entries below it can hold the least distance.
        first = int(np.argmin(flat))
        above = min(distance(*divmod(first, width)), 0.0 if colliding else np.inf)
        near = np.flatnonzero(flat <= above) if np.isfinite(above) else np.arange(flat.size)
        _least(scene, distance, hull_distance, flat[near], near, width)
    for k, run in _runs(colliding):
        _least(scene, distance, hull_distance, bound[run, k], run * width + k, width)
    colliding |= {key for key, (d, _, _) in exact.items() if d <= 0.0}
    return exact, colliding, len(exact) + len(hull) + tests


def _least(scene, distance, hull_distance, bounds: np.ndarray, at: np.ndarray, width: int):
    """Best-first: the least exact distance among the flat (step, pair) indices `at` whose
    capsule bounds are `bounds`; returns it. The bounds are taken in increasing order from a
    sorted array; the entries refined (to a hull's distance, or an exact one) wait in a heap."""
    order = np.argsort(bounds, kind="stable")
    bounds, at = bounds[order].tolist(), at[order].tolist()
    heap: list = []  # (bound, exact?, index)
    nxt = 0
    while nxt < len(bounds) or heap:
        if heap and (nxt == len(bounds) or heap[0][0] <= bounds[nxt]):
            b, is_exact, index = heapq.heappop(heap)
            if is_exact:
                return b
            heapq.heappush(heap, (distance(*divmod(index, width)), True, index))
            continue
        b, index = bounds[nxt], at[nxt]
        nxt += 1
        step, k = divmod(index, width)
        if scene.is_mesh(k):
            heapq.heappush(heap, (max(b, hull_distance(step, k)), False, index))
        else:
            heapq.heappush(heap, (distance(step, k), True, index))
    return np.inf


def _runs(colliding: set) -> list[tuple[int, np.ndarray]]:
    """(pair, steps) of every run of consecutive steps at which a pair collides."""
    by_pair: dict[int, list[int]] = {}
    for step, k in sorted(colliding):
        by_pair.setdefault(k, []).append(step)
    out = []
    for k, steps in sorted(by_pair.items()):
        arr = np.array(steps)
        out += [(k, run) for run in np.split(arr, np.flatnonzero(np.diff(arr) > 1) + 1)]
    return out


def _closest(exact: dict, pairs: tuple[Pair, ...], t: np.ndarray) -> Contact | None:
    if not exact:
        return None
    (step, k), (d, p1, p2) = min(exact.items(), key=lambda item: item[1][0])
    return _contact(pairs[k], d, p1, p2, t, step)


def _spans(exact, colliding, pairs: tuple[Pair, ...], t: np.ndarray) -> tuple[CollisionSpan, ...]:
    """Every run of consecutive steps at which one pair is in collision, by time."""
    out = []
    for k, run in _runs(colliding):
        step = min((s for s in run.tolist() if (s, k) in exact), key=lambda s: exact[s, k][0])
        d, p1, p2 = exact[step, k]
        deepest = _contact(pairs[k], min(d, 0.0), p1, p2, t, step)
        first, last = int(run[0]), int(run[-1])
        out.append(CollisionSpan(first, last, float(t[first]), float(t[last]), deepest))
    return tuple(sorted(out, key=lambda s: (s.start, s.pair.label)))


def _contact(pair: Pair, d: float, p1, p2, t: np.ndarray, step: int) -> Contact:
    return Contact(pair, d, float(t[step]), step, _xyz(p1), _xyz(p2))


def _xyz(p: np.ndarray) -> tuple[float, float, float]:
    return (float(p[0]), float(p[1]), float(p[2]))


def _unverified(note: str, steps: int) -> CollisionReport:
    return CollisionReport(False, note, steps, (), (), None, ())


def _trajectory(t: object, q: object, D: int) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float)
    if t.ndim != 1 or q.shape != (len(t), D):
        raise TaskError(
            f"collision check: expected t (N+1,) and q (N+1, {D}), got {t.shape} and {q.shape}"
        )
    if not (np.isfinite(t).all() and np.isfinite(q).all()):
        raise TaskError("collision check: the trajectory holds non-finite values")
    return t, q
