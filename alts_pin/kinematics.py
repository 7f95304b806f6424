"""Forward kinematics of many configurations at once, in numpy, and the Jacobians of points.

Pinocchio computes one configuration per call; the clearance term needs every joint frame of
thousands of rollout steps per learner update. `BatchKinematics` chains the joint placements
one joint at a time, oMj = oMparent · jointPlacement · X(θ), with X a rotation about the joint's
axis (revolute, continuous; Rodrigues) or a translation along it (prismatic), as arrays whose
last axis is the batch (3 × 3 × B rotations: every product runs over contiguous B-vectors).
Joints that no planned joint moves are computed once, by Pinocchio, on a Data of its own.
tests/test_capsules.py checks it against Pinocchio's `forwardKinematics`.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cached_property

import numpy as np
import pinocchio as pin

from .errors import RobotError
from .robot import CONTINUOUS, Robot

__all__ = ["BatchKinematics", "Frames"]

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


class Frames:
    """The joint frames of B configurations: rotations `R` (J, 3, 3, B) and origins `p`
    (J, 3, B) in the world (joint 0 is the universe); `axes` (J, 3, B) the joints' axes."""

    def __init__(self, R: np.ndarray, p: np.ndarray, local_axes: np.ndarray) -> None:
        self.R, self.p, self._local_axes = R, p, local_axes
        self.B = R.shape[-1]

    @cached_property
    def axes(self) -> np.ndarray:
        """Each joint's axis in the world (J, 3, B); computed when a Jacobian asks."""
        return np.einsum("jikb,jk->jib", self.R, self._local_axes)

    def points_at(self, joints: np.ndarray, local: np.ndarray, batch: np.ndarray) -> np.ndarray:
        """World points (3, m) of points `local` (m, 3) fixed on `joints` (m,), each in its own
        configuration `batch` (m,) of the B."""
        R, p = self.R[joints, :, :, batch], self.p[joints, :, batch]  # (m, 3, 3), (m, 3)
        return (np.einsum("mik,mk->mi", R, local) + p).T

    def points(self, joints: np.ndarray, local: np.ndarray) -> np.ndarray:
        """World points (3, B, S) of points `local` (S, 3) fixed in the frames of `joints` (S,)."""
        R, p = self.R[joints], self.p[joints]  # (S, 3, 3, B), (S, 3, B)
        out = np.einsum("sikb,sk->ibs", R, local)
        out += np.moveaxis(p, 0, -1)
        return out

    def rotation(self, j: int) -> np.ndarray:
        """R of joint j as a (B, 3, 3) array."""
        return np.moveaxis(self.R[j], -1, 0)

    def origin(self, j: int) -> np.ndarray:
        """The origin of joint j as a (B, 3) array."""
        return self.p[j].T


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
            self._local.append((R0, t0, R0 @ K, R0 @ K @ K, R0 @ axis, prismatic, axis))
        self.prismatic = np.array([False, *(jt[5] for jt in self._local[1:])])
        self._axes = np.array([np.zeros(3), *(jt[6] for jt in self._local[1:])])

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
        B = len(q)
        R = np.empty((self.njoints, 3, 3, B))
        p = np.empty((self.njoints, 3, B))
        for j in range(self.njoints):
            if not self.moving[j]:
                R[j], p[j] = self._held[j][0][:, :, None], self._held[j][1][:, None]
                continue
            R0, t0, A1, A2, R0a, prismatic, _ = self._local[j]
            th = theta[:, j - 1]
            if prismatic:
                local_R, local_t = R0[:, :, None], t0[:, None] + R0a[:, None] * th
            else:  # R0 · Rot(axis, θ) = R0 + sin θ · R0 K + (1 − cos θ) · R0 K²
                s, c = np.sin(th), 1.0 - np.cos(th)
                local_R, local_t = R0[:, :, None] + A1[:, :, None] * s + A2[:, :, None] * c, t0
            Rp = R[self.parents[j]]
            R[j] = np.einsum("imb,mkb->ikb", Rp, np.broadcast_to(local_R, (3, 3, B)))
            p[j] = p[self.parents[j]] + np.einsum(
                "imb,mb->ib", Rp, np.broadcast_to(local_t.reshape(3, -1), (3, B))
            )
        return Frames(R, p, self._axes)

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
            z = frames.axes[k][:, :, None]  # (3, B, 1)
            if self.prismatic[k]:  # the point moves along the axis
                rate = z[0] * n[0] + z[1] * n[1] + z[2] * n[2]
            else:  # it turns about the axis: n · (z × (x − o)) = z · ((x − o) × n)
                v = x - frames.p[k][:, :, None]
                rate = (
                    z[0] * (v[1] * n[2] - v[2] * n[1])
                    + z[1] * (v[2] * n[0] - v[0] * n[2])
                    + z[2] * (v[0] * n[1] - v[1] * n[0])
                )
            out += (rate * on)[:, :, None] * self.coef[k - 1]
        return out
