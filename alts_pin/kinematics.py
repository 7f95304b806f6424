"""Forward kinematics of many configurations at once, in numpy, and the Jacobians of points.

Pinocchio computes one configuration per call; the clearance term needs every joint frame of
thousands of rollout steps per learner update. `BatchKinematics` chains the joint placements as
(B, 3, 3) / (B, 3) arrays, one joint at a time: oMj = oMparent · jointPlacement · X(θ), with
X a rotation about the joint's axis (revolute, continuous) or a translation along it
(prismatic). Joints that no planned joint moves are computed once, by Pinocchio, on a Data of
its own. tests/test_kinematics.py checks it against Pinocchio's `forwardKinematics`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from .errors import RobotError
from .robot import CONTINUOUS, Robot

__all__ = ["BatchKinematics"]

_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}


def _axis_and_kind(joint: object) -> tuple[np.ndarray, bool]:
    """(unit axis in the joint frame, is prismatic) of a 1-DOF joint model."""
    name = joint.shortname()
    if name in CONTINUOUS or name.startswith("JointModelR"):
        prismatic = False
    elif name.startswith("JointModelP"):
        prismatic = True
    else:
        raise RobotError(f"batched kinematics: unsupported joint {name}")
    tail = name.removeprefix("JointModel").lstrip("RP").removeprefix("UB")
    if tail in _AXES:
        axis = np.array(_AXES[tail])
    else:  # RevoluteUnaligned, RevoluteUnboundedUnaligned, PrismaticUnaligned
        axis = np.array(joint.extract().axis, dtype=float)
    return axis / np.linalg.norm(axis), prismatic


class BatchKinematics:
    """Joint frames of `robot` for batches of values of the planned `joints` (the other joints
    held at `q_fixed`, mimic joints following their master)."""

    def __init__(self, robot: Robot, joints: Sequence[str], q_fixed: object = None) -> None:
        model = robot.model
        self.robot, self.joints = robot, tuple(joints)
        self.q_fixed = robot.default_q_fixed() if q_fixed is None else robot.check_q(q_fixed)
        self.njoints = model.njoints
        self.parents = np.array(model.parents, dtype=int)
        #: coef[k, d]: ∂θ_k / ∂q_d, how model joint k+1 follows planned joint d (1, a mimic's
        #: multiplier, or 0)
        D = len(self.joints)
        planned = robot.joint_indices(self.joints)
        eye = np.zeros((robot.nq, D))
        eye[planned, np.arange(D)] = 1.0
        self.coef = eye + self._mimic_rows(robot, eye)
        self.moving = np.zeros(self.njoints, dtype=bool)  # moved by a planned joint
        for j in range(1, self.njoints):
            own = bool(np.any(self.coef[j - 1]))
            self.moving[j] = own or self.moving[self.parents[j]]
        self.driven = np.array([False, *np.any(self.coef, axis=1)])  # its own value moves
        # Supports: support[j, k] is True when joint k lies on the path from the root to j.
        self.support = np.zeros((self.njoints, self.njoints), dtype=bool)
        for j in range(1, self.njoints):
            self.support[j] = self.support[self.parents[j]]
            self.support[j, j] = True
        data = model.createData()  # our own: the robot's shared Data is never touched
        pin.forwardKinematics(model, data, robot.model_q(self.q_fixed))
        self._held = [
            (np.array(data.oMi[j].rotation), np.array(data.oMi[j].translation))
            for j in range(self.njoints)
        ]
        self._local: list = [None]  # per joint: R0, t0, R0 K, R0 K², R0 axis, prismatic, axis
        for j in range(1, self.njoints):
            axis, prismatic = _axis_and_kind(model.joints[j])
            M = model.jointPlacements[j]
            R0, t0 = np.array(M.rotation), np.array(M.translation)
            K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
            self._local.append(
                (
                    _constant(R0),
                    [_snap(x) for x in t0],
                    _constant(R0 @ K),
                    _constant(R0 @ K @ K),
                    [_snap(x) for x in R0 @ axis],
                    prismatic,
                    tuple(_snap(x) for x in axis),
                )
            )
        self.prismatic = np.array([False, *(jt[5] for jt in self._local[1:])])

    def held_origin(self, joint: int) -> np.ndarray:
        """The origin (3,) of a joint frame at the held configuration (all joints at q_fixed)."""
        return self._held[joint][1].copy()

    @staticmethod
    def _mimic_rows(robot: Robot, eye: np.ndarray) -> np.ndarray:
        out = np.zeros_like(eye)
        for m in robot.mimic:
            k, master = robot.joint_names.index(m.joint), robot.joint_names.index(m.master)
            out[k] += m.multiplier * eye[master]
        return out

    def placements(self, q: np.ndarray) -> Frames:
        """Every joint frame in the world for planned-joint values q (B, D)."""
        q = np.asarray(q, dtype=float)
        theta = self.robot.full_configurations(self.joints, q, self.q_fixed)  # (B, nq)
        R: list[Matrix] = []
        p: list[Vector] = []
        axes: list[Vector] = []
        for j in range(self.njoints):
            if not self.moving[j]:
                Rh, ph = self._held[j]
                R.append(_constant(Rh))
                p.append([float(x) for x in ph])
            else:
                R0, t0, A1, A2, R0a, prismatic, _ = self._local[j]
                parent = self.parents[j]
                th = theta[:, j - 1]
                if prismatic:
                    local_R, local_t = (
                        R0,
                        [_add(t, _mul(a, th)) for t, a in zip(t0, R0a, strict=True)],
                    )
                else:  # R0 · Rot(axis, θ) = R0 + sin θ · R0 K + (1 − cos θ) · R0 K²
                    s, c = np.sin(th), 1.0 - np.cos(th)
                    local_R = [
                        [
                            _add(R0[i][k], _add(_mul(A1[i][k], s), _mul(A2[i][k], c)))
                            for k in range(3)
                        ]
                        for i in range(3)
                    ]
                    local_t = t0
                R.append(_matmul(R[parent], local_R))
                p.append([_add(p[parent][i], _dot3(R[parent][i], local_t)) for i in range(3)])
            axis = self._local[j][6] if j else (0.0, 0.0, 0.0)
            axes.append([_dot3(R[j][i], axis) for i in range(3)])
        return Frames(len(q), R, p, axes)

    def distance_gradient(
        self, frames: Frames, x: np.ndarray, body: np.ndarray, n: np.ndarray
    ) -> np.ndarray:
        """n · ∂x/∂q (B, P, D): how the points x (3, B, P), fixed on the frames of the joints
        `body` (P,), move along the directions n (3, B, P) per planned joint value."""
        _, B, P = x.shape
        out = np.zeros((B, P, len(self.joints)))
        for k in np.flatnonzero(self.driven):
            on = self.support[body, k]  # (P,) the point rides on joint k
            if not on.any():
                continue
            z = [_column(e) for e in frames.axes[k]]  # (B, 1) or constants
            if self.prismatic[k]:  # the point moves along the axis
                rate = z[0] * n[0] + z[1] * n[1] + z[2] * n[2]
            else:  # it turns about the axis: n · (z × (x − o)) = z · ((x − o) × n)
                v = [x[i] - _column(frames.p[k][i]) for i in range(3)]
                rate = (
                    z[0] * (v[1] * n[2] - v[2] * n[1])
                    + z[1] * (v[2] * n[0] - v[0] * n[2])
                    + z[2] * (v[0] * n[1] - v[1] * n[0])
                )
            out += (rate * on)[:, :, None] * self.coef[k - 1]
        return out


# ---- frames as 3 × 3 entries, each a constant or one value per configuration ---------------
# Structure of arrays: a constant entry (a zero of a joint's axis, a held joint) costs nothing,
# and every product runs over contiguous (B,) arrays instead of many small 3 × 3 matrices.
Entry = float | np.ndarray
Matrix = list[list[Entry]]
Vector = list[Entry]
_SNAP = 1e-14  # constants this close to 0 or 1 are taken as 0 or 1 (rounding of rpy = π/2)


class Frames:
    """The joint frames of a batch of B configurations: `R[j][i][k]`, `p[j][i]`, `axes[j][i]`
    (world axis of joint j), each entry a float or a (B,) array."""

    def __init__(self, B: int, R: list[Matrix], p: list[Vector], axes: list[Vector]) -> None:
        self.B, self.R, self.p, self.axes = B, R, p, axes

    def points(self, joints: np.ndarray, local: np.ndarray) -> np.ndarray:
        """World points (3, B, S) of points `local` (S, 3) fixed in the frames of `joints` (S,)."""
        out = np.empty((3, self.B, len(joints)))
        for s, (j, x) in enumerate(zip(joints, local, strict=True)):
            for i in range(3):
                out[i, :, s] = _add(self.p[j][i], _dot3(self.R[j][i], x))
        return out

    def rotation(self, j: int) -> np.ndarray:
        """R of joint j as a (B, 3, 3) array."""
        return np.stack(
            [np.stack([np.broadcast_to(e, (self.B,)) for e in row], -1) for row in self.R[j]], -2
        )

    def origin(self, j: int) -> np.ndarray:
        """The origin of joint j as a (B, 3) array."""
        return np.stack([np.broadcast_to(e, (self.B,)) for e in self.p[j]], -1)


def _snap(x: float) -> float:
    x = float(x)
    return (
        0.0
        if abs(x) < _SNAP
        else 1.0
        if abs(x - 1.0) < _SNAP
        else -1.0
        if abs(x + 1.0) < _SNAP
        else x
    )


def _constant(M: np.ndarray) -> Matrix:
    return [[_snap(x) for x in row] for row in np.asarray(M)]


def _is_zero(x: Entry) -> bool:
    return isinstance(x, float) and x == 0.0


def _mul(x: Entry, y: Entry) -> Entry:
    if _is_zero(x) or _is_zero(y):
        return 0.0
    if isinstance(x, float) and x == 1.0:
        return y
    if isinstance(y, float) and y == 1.0:
        return x
    return x * y


def _add(x: Entry, y: Entry) -> Entry:
    if _is_zero(x):
        return y
    if _is_zero(y):
        return x
    return x + y


def _dot3(row: Vector, v: Sequence[Entry]) -> Entry:
    return _add(_mul(row[0], v[0]), _add(_mul(row[1], v[1]), _mul(row[2], v[2])))


def _matmul(A: Matrix, B: Matrix) -> Matrix:
    return [[_dot3(A[i], [B[0][k], B[1][k], B[2][k]]) for k in range(3)] for i in range(3)]


def _column(x: Entry) -> Entry:
    """An entry as a (B, 1) column against (B, P) arrays (constants stay floats)."""
    return x if isinstance(x, float) else x[:, None]
