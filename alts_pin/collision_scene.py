"""The robot's collision geometry with the obstacles added, placed at one configuration at a
time: coal's exact distances and collision tests per pair, and convex-hull bounds of them.

Two Pinocchio geometry models share the pairs: the collision geometry as the URDF gives it
(meshes as coal's BVH models), and the same with every mesh replaced by its convex hull. A
hull holds its mesh, so its distance (coal's GJK, a few µs where a mesh takes up to ms) is a
lower bound of the mesh's; for a pair of primitives the two are the same number. Both run on
Data of their own: the robot's shared Data is never touched.
"""

from __future__ import annotations

import weakref
from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from .kinematics import BatchKinematics
from .obstacles import Obstacle
from .pairs import Pair
from .robot import Robot

__all__ = ["CollisionScene", "mesh_hulls", "pair_indices", "scene_geometry"]

_HULLS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_TRIANGLES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def mesh_hulls(robot: Robot) -> list:
    """Per geometry object of the robot's collision model: its mesh's convex hull (a coal
    ConvexBase), or None where it is not a mesh. Built once per robot."""
    if robot not in _HULLS:
        import coal

        out = []
        for g in robot.collision_model.geometryObjects:
            shape = g.geometry
            if isinstance(shape, coal.BVHModelBase) and shape.num_vertices >= 4:
                points = coal.StdVec_Vec3s()
                for v in np.asarray(shape.vertices(), dtype=float).reshape(-1, 3):
                    points.append(v)
                out.append(coal.Convex.convexHull(points, False, "Qt"))
            else:
                out.append(None)
        _HULLS[robot] = out
    return _HULLS[robot]


def scene_geometry(
    geometry: pin.GeometryModel,
    obstacles: Sequence[Obstacle],
    pairs: Sequence[tuple[int, int]],
    shapes: Sequence[object | None] = (),
) -> pin.GeometryModel:
    """A copy of the robot's `geometry` with the obstacles added (index ngeoms + k, named
    `obstacle_k` from 1, on the universe) and one collision pair per (i, j), in that order;
    `shapes[i]`, where given and not None, replaces object i's shape (a mesh's hull)."""
    out = pin.GeometryModel()
    for i, g in enumerate(geometry.geometryObjects):
        shape = shapes[i] if i < len(shapes) and shapes[i] is not None else g.geometry
        out.addGeometryObject(pin.GeometryObject(g.name, g.parentJoint, g.placement, shape))
    for k, o in enumerate(obstacles):
        out.addGeometryObject(pin.GeometryObject(f"obstacle_{k + 1}", 0, o.placement, o.geometry()))
    for i, j in pairs:
        out.addCollisionPair(pin.CollisionPair(i, j))
    return out


def pair_indices(geometry: pin.GeometryModel, pairs: Sequence[Pair]) -> list[tuple[int, int]]:
    """The (i, j) of `scene_geometry` for each Pair, from the geometry objects' names."""
    index = {g.name: k for k, g in enumerate(geometry.geometryObjects)}
    n = geometry.ngeoms
    return [
        (index[p.geometry], index[p.other_geometry] if p.is_self else n + p.obstacle) for p in pairs
    ]


def _triangles(robot: Robot, index: int) -> np.ndarray:
    """The triangles (t, 3, 3) of the robot's mesh `index`, in its geometry frame."""
    meshes = _TRIANGLES.setdefault(robot, {})
    if index not in meshes:
        shape = robot.collision_model.geometryObjects[index].geometry
        v = np.asarray(shape.vertices(), dtype=float).reshape(-1, 3)
        tri = [shape.tri_indices(i) for i in range(shape.num_tris)]
        meshes[index] = v[np.array([[t[0], t[1], t[2]] for t in tri], dtype=int)]
    return meshes[index]


def winding_number(triangles: np.ndarray, point: np.ndarray) -> float:
    """How many times the closed triangle mesh (t, 3, 3) winds around `point` (3,): 1 inside,
    0 outside (the solid angles of the triangles, Van Oosterom and Strackee, over 4π)."""
    a, b, c = (triangles[:, k] - point for k in range(3))
    la, lb, lc = (np.linalg.norm(x, axis=1) for x in (a, b, c))
    det = np.einsum("ij,ij->i", a, np.cross(b, c))
    den = la * lb * lc + np.einsum("ij,ij->i", a, b) * lc
    den += np.einsum("ij,ij->i", b, c) * la + np.einsum("ij,ij->i", c, a) * lb
    return float(np.sum(np.arctan2(det, den)) / (2.0 * np.pi))


class CollisionScene:
    """The geometry of `robot` and `obstacles` (index ngeoms + k), with one coal pair per
    candidate (i, j, Pair) of alts_pin/pairs.py, in that order."""

    def __init__(
        self,
        robot: Robot,
        kin: BatchKinematics,
        geometry: pin.GeometryModel,
        obstacles: Sequence[Obstacle],
        candidates: Sequence[tuple],
    ) -> None:
        self.robot, self.kin, self.model = robot, kin, robot.model
        hulls = mesh_hulls(robot)
        index_pairs = [(i, j) for i, j, _ in candidates]
        exact = scene_geometry(geometry, obstacles, index_pairs)
        hull = scene_geometry(geometry, obstacles, index_pairs, hulls)
        n = geometry.ngeoms
        self._models = (exact, hull)
        self._data = [self.model.createData(), self.model.createData()]
        self._geometry_data = [pin.GeometryData(exact), pin.GeometryData(hull)]
        #: per candidate: whether a mesh is involved (else the hull distance is exact)
        self._mesh = [
            hulls[i] is not None or (j < n and hulls[j] is not None) for i, j, _ in candidates
        ]
        self._index = {id(c): k for k, c in enumerate(candidates)}
        self._candidates, self._obstacles, self._n = list(candidates), tuple(obstacles), n
        self.kept = list(range(len(candidates)))  # coal pair of each kept pair
        self._qm: np.ndarray | None = None
        self._placed = [None, None]  # the step each model is placed at

    def keep(self, kept: Sequence[tuple]) -> None:
        """Check only `kept` (a sub-list of the candidates) from now on, in its order."""
        self.kept = [self._index[id(c)] for c in kept]

    def trajectory(self, values: np.ndarray) -> None:
        """The configurations to place at, from planned-joint values (N+1, D)."""
        full = self.robot.full_configurations(self.kin.joints, values, self.kin.q_fixed)
        self._qm = self.robot.model_q(full)
        self._placed = [None, None]

    def is_mesh(self, k: int) -> bool:
        """Whether the k-th kept pair involves a mesh (its hull bound is not exact)."""
        return self._mesh[self.kept[k]]

    def distance(
        self, step: int, k: int, hull: bool = False
    ) -> tuple[float, np.ndarray, np.ndarray]:
        """Signed distance (m) of the k-th kept pair at `step` and its nearest points (world),
        on the collision geometry, or (`hull`) on the meshes' convex hulls."""
        which = int(hull)
        self._place(step, which)
        res = pin.computeDistance(self._models[which], self._geometry_data[which], self.kept[k])
        p1, p2 = np.array(res.getNearestPoint1()), np.array(res.getNearestPoint2())
        return float(res.min_distance), p1, p2

    def collides(self, step: int, k: int) -> bool:
        """Whether the k-th kept pair is in collision at `step` (coal's collision test)."""
        self._place(step, 0)
        return bool(pin.computeCollision(self._models[0], self._geometry_data[0], self.kept[k]))

    def swallows(self, step: int, k: int) -> float | None:
        """Where the k-th kept pair is a mesh and an obstacle that it holds wholly inside (coal's
        meshes are surfaces: no triangle touches it), a signed distance for it: minus its gap
        to the surface and its inner diameter, at least that deep. Else None."""
        i, j, _ = self._candidates[self.kept[k]]
        if j < self._n or not self._mesh[self.kept[k]]:
            return None
        self._place(step, 0)
        o = self._obstacles[j - self._n]
        M = self._geometry_data[0].oMg[i]
        local = M.actInv(np.array(o.position))
        if abs(winding_number(_triangles(self.robot, i), local)) < 0.5:
            return None
        gap = pin.computeDistance(self._models[0], self._geometry_data[0], self.kept[k])
        return -(max(float(gap.min_distance), 0.0) + 2.0 * o.inradius)

    def at_reference(self, own: Sequence[tuple]) -> np.ndarray:
        """Distances of the given candidates at the held posture (the contact test); where the
        hulls are apart, their distance (a lower bound, > 0: apart is all the test asks)."""
        qm = self.robot.model_q(self.kin.q_fixed)
        out = []
        for which in (1, 0):
            pin.updateGeometryPlacements(
                self.model, self._data[which], self._models[which], self._geometry_data[which], qm
            )
            self._placed[which] = None
        for c in own:
            k = self._index[id(c)]
            d = pin.computeDistance(self._models[1], self._geometry_data[1], k).min_distance
            if d <= 0.0 and self._mesh[k]:
                d = pin.computeDistance(self._models[0], self._geometry_data[0], k).min_distance
            out.append(float(d))
        return np.array(out)

    def _place(self, step: int, which: int) -> None:
        if self._placed[which] != step:
            pin.updateGeometryPlacements(
                self.model,
                self._data[which],
                self._models[which],
                self._geometry_data[which],
                self._qm[step],
            )
            self._placed[which] = step
