"""Landmarks in task space for a task: the cost term (`core/landmark.py`) of its task-space vias,
with the batched robot functions the term reads (the planned frame's pose and Jacobians) on a
Pinocchio Data of their own, and the landmark weights in units consistent with a joint via's.

A joint via weighs w per rad². A frame `lever` metres from the chain's first joint moves about
lever × δq for δq of every joint, so w / lever² per m² prices a position error like the joint
error that causes it, and w per rad² prices an orientation error; the defaults are `GAIN` times
those. A landmark is a penalty where a joint via of the default profile is a constraint: on
held-out tasks (4- and 8-link planar arms, UR3 and UR10 poses, an xArm7 pose) the gain 1 left
up to 0.16 mm, 10 up to 0.023 mm at the same optimizer gaps, and 100 made Gauss–Newton slower to
converge (0.02 mm where 10 gave 0.0075): 10.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .core.landmark import Landmark
from .kinematics import BatchKinematics
from .tasks import Task

__all__ = ["FramePose", "landmark_term", "lever"]

FEW = 64  # up to this many configurations, Pinocchio's own forward kinematics is the faster
GAIN = 10.0  # the default landmark weights over the joint via weight in consistent units


class FramePose:
    """The planned frame's pose for many planned-joint configurations at once (for every rollout
    of a learner update), and its Jacobians for one (for Gauss–Newton)."""

    def __init__(self, task: Task):
        robot = task.robot
        self.task, self.robot = task, robot
        self.kin = BatchKinematics(robot, task.joints, task.q_fixed)
        frame = robot.model.frames[robot.frame_id]
        self.parent = int(frame.parentJoint)
        self.rot_f = np.array(frame.placement.rotation)
        self.pos_f = np.array(frame.placement.translation)
        self.data = robot.model.createData()  # its own: the robot's shared Data is never touched
        self.columns = robot.joint_indices(task.joints)
        # Pinocchio's q of the held posture, and where each planned joint's value goes in it:
        # a direct write where every planned joint has one number and no joint mimics one
        model = robot.model
        joints = [model.joints[model.getJointId(j)] for j in task.joints]
        masters = {m.master for m in robot.mimic}
        self.direct = all(j.nq == 1 for j in joints) and not masters & set(task.joints)
        self.base = robot.model_q(task.q_fixed)
        self.slots = np.array([j.idx_q for j in joints], dtype=int)

    def pose(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Positions (B, 3) and rotations (B, 3, 3) of the frame for q (B, D): Pinocchio one
        configuration at a time for a learner update's few (~5 µs each), the numpy chain of
        `BatchKinematics` for many."""
        q = np.asarray(q, float)
        if len(q) <= FEW:
            r, model, data = self.robot, self.robot.model, self.data
            pos, rot = np.empty((len(q), 3)), np.empty((len(q), 3, 3))
            for k, qk in enumerate(self._model_q(q)):
                pin.forwardKinematics(model, data, qk)
                m = pin.updateFramePlacement(model, data, r.frame_id)
                pos[k], rot[k] = m.translation, m.rotation
            return pos, rot
        frames = self.kin.placements(q)
        rj, pj = frames.R[self.parent], frames.p[self.parent]  # (3, 3, B), (3, B)
        rot = np.einsum("ikb,kl->bil", rj, self.rot_f)
        pos = (pj + np.einsum("ikb,k->ib", rj, self.pos_f)).T
        return pos, rot

    def _model_q(self, q: np.ndarray) -> np.ndarray:
        """Pinocchio's configurations (B, nq) of planned-joint values q (B, D)."""
        if not self.direct:
            return self.robot.model_q(self.task.full_q(q))
        out = np.repeat(self.base[None], len(q), axis=0)
        out[:, self.slots] = q
        return out

    def jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """∂p/∂q in world axes and the rotation's ∂δ/∂q in the frame's own axes (R(q + dq) =
        R exp(δ)), (3, D) each, at planned-joint values q (D,)."""
        r = self.robot
        model_q = r.model_q(self.task.full_q(np.asarray(q, float)))
        pin.computeJointJacobians(r.model, self.data, model_q)
        pin.updateFramePlacements(r.model, self.data)
        jac = pin.getFrameJacobian(r.model, self.data, r.frame_id, pin.LOCAL_WORLD_ALIGNED)
        jac = r.with_mimic_columns(np.array(jac))[:, self.columns]
        rot = np.array(self.data.oMf[r.frame_id].rotation)
        return jac[:3], rot.T @ jac[3:]


def lever(task: Task) -> float:
    """How far the frame is from the first planned joint at the vias' configurations (m)."""
    pose = FramePose(task)
    qs = np.array([v.q for v in task.vias] or [task.start])
    frames = pose.kin.placements(qs)
    first = int(task.robot.model.getJointId(task.joints[0]))
    pos, _ = pose.pose(qs)
    return float(np.linalg.norm(pos - frames.p[first].T, axis=1).mean())


def landmark_term(
    task: Task, via_weight: float, weight: float | None, rotation_weight: float | None
) -> Landmark | None:
    """The landmark term of the task's task-space vias (None without any); weights None are
    the defaults above, from the joint via weight `via_weight`."""
    vias = [(v, m) for v, m in zip(task.vias, task.via_steps, strict=True) if v.space == "task"]
    if not vias:
        return None
    if weight is None:
        weight = GAIN * via_weight / max(lever(task), 1e-3) ** 2
    if rotation_weight is None:
        rotation_weight = GAIN * via_weight
    pose = FramePose(task)
    rotations = np.full((len(vias), 3, 3), np.nan)
    for k, (v, _) in enumerate(vias):
        if v.rotation is not None:
            rotations[k] = v.rotation
    # a via's own weight (per m²) scales its position and orientation weights alike
    scales = np.array([1.0 if v.weight is None else v.weight / weight for v, _ in vias])
    return Landmark(
        weight=float(weight),
        scales=scales,
        at=np.array([m for _, m in vias]),
        positions=np.array([task.via_position(v) for v, _ in vias]),
        rotations=rotations,
        rotation_weight=float(rotation_weight),
        pose=pose.pose,
        jacobian=pose.jacobian,
    )
