"""A landmark in task space as a term of the cost: the planned frame's position (and orientation)
at a via time, by forward kinematics of every rollout.

    w_p |p(q_m) − p*|² + w_r |log₃(R*ᵀ R(q_m))|²,   charged to step m − 1,

with p, R the frame's pose for the planned joints' values q_m at the via's step. The term needs
the robot: it receives batched functions from the library (`pose`: configurations (B, D) → p
(B, 3), R (B, 3, 3); `jacobian`: one configuration (D,) → the position's world-aligned and the
rotation's local Jacobians (3, D) each), never a Pinocchio object. It couples the joints and is
not quadratic in the weights; its residuals and their Jacobian in q serve the Gauss–Newton
reference (`core/gauss_newton.py`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .terms import AtSteps

Pose = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
Jacobian = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class Landmark(AtSteps):
    """Landmarks at steps `at` (V,): positions (V, 3) and rotations (V, 3, 3) (NaN: position
    only); `weight` per m², `rotation_weight` per rad², both times each landmark's `scales`
    (V,) (a via's own weight; None: 1)."""

    scales: np.ndarray | None = None
    positions: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    rotations: np.ndarray = field(default_factory=lambda: np.zeros((0, 3, 3)))
    rotation_weight: float = 0.0
    pose: Pose | None = field(default=None, repr=False, compare=False)
    jacobian: Jacobian | None = field(default=None, repr=False, compare=False)

    name = "landmark"

    @property
    def oriented(self) -> np.ndarray:
        """Which landmarks have an orientation, (V,)."""
        return ~np.isnan(self.rotations[:, 0, 0])

    def errors(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Position errors (…, V, 3) (m) and rotation errors log₃(R*ᵀR) (…, V, 3) (rad) of the
        planned joints' values q (…, D, V) at the landmarks' steps."""
        lead, d, v = q.shape[:-2], q.shape[-2], q.shape[-1]
        flat = np.moveaxis(q, -1, -2).reshape(-1, d)  # (… · V, D)
        p, rot = self.pose(flat)
        p = p.reshape(*lead, v, 3) - self.positions
        log = np.zeros_like(p)
        oriented = self.oriented
        if oriented.any():  # R*ᵀR of the oriented landmarks only (a position has no R*)
            rot = rot.reshape(*lead, v, 3, 3)[..., oriented, :, :]
            rel = np.swapaxes(self.rotations[oriented], -1, -2) @ rot
            log[..., oriented, :] = log3(rel)
        return p, log

    def _per_via(self, q: np.ndarray) -> np.ndarray:
        """The cost of each landmark, (…, V)."""
        p, log = self.errors(q)
        cost = self.weight * (p * p).sum(-1) + self.rotation_weight * (log * log).sum(-1)
        return cost if self.scales is None else cost * self.scales

    def gauss_newton(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Weighted residuals r (R,) and their Jacobian in q (R, D, V) at the planned joints'
        values q (D, V), R = 3 per landmark (+ 3 per oriented one): |r|² is the term."""
        p, log = self.errors(q)
        rows, jac = [], []
        d, v = q.shape
        scales = np.ones(v) if self.scales is None else self.scales
        for k in range(v):
            jp, jr = self.jacobian(q[:, k])
            root = np.sqrt(self.weight * scales[k])
            rows.append(root * p[k])
            block = np.zeros((3, d, v))
            block[:, :, k] = root * jp
            jac.append(block)
            if self.oriented[k]:
                root = np.sqrt(self.rotation_weight * scales[k])
                rows.append(root * log[k])
                block = np.zeros((3, d, v))
                block[:, :, k] = root * jlog3(log[k]) @ jr
                jac.append(block)
        return np.concatenate(rows), np.concatenate(jac)


def log3(r: np.ndarray) -> np.ndarray:
    """The rotation vectors (…, 3) of rotation matrices (…, 3, 3): log₃, as Pinocchio's `log3`."""
    cos = np.clip((np.trace(r, axis1=-2, axis2=-1) - 1.0) / 2.0, -1.0, 1.0)
    vee = 0.5 * np.stack(
        [r[..., 2, 1] - r[..., 1, 2], r[..., 0, 2] - r[..., 2, 0], r[..., 1, 0] - r[..., 0, 1]],
        axis=-1,
    )  # sin θ · axis
    sin = np.linalg.norm(vee, axis=-1)
    theta = np.arctan2(sin, cos)  # well conditioned at 0 and π, where arccos is not
    small = theta < 1e-6
    scale = np.where(small, 1.0 + theta**2 / 6.0, theta / np.where(small, 1.0, sin))
    out = scale[..., None] * vee
    near_pi = theta > np.pi - 1e-4  # sin θ vanishes: the axis from the symmetric part
    if np.any(near_pi):
        sym = (r[near_pi] + np.swapaxes(r[near_pi], -1, -2)) / 2.0 - cos[near_pi][
            ..., None, None
        ] * (np.eye(3))
        k = np.argmax(np.diagonal(sym, axis1=-2, axis2=-1), axis=-1)
        axis = np.take_along_axis(sym, k[:, None, None].repeat(3, -1), axis=-2)[:, 0]
        axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
        sign = np.where((axis * vee[near_pi]).sum(-1) < 0, -1.0, 1.0)
        out[near_pi] = (sign * theta[near_pi])[:, None] * axis
    return out


def jlog3(w: np.ndarray) -> np.ndarray:
    """d log₃(R exp(δ)) / dδ at δ = 0, R = exp(w): the inverse of the right Jacobian (3, 3)."""
    theta = float(np.linalg.norm(w))
    skew = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    if theta < 1e-6:
        return np.eye(3) + 0.5 * skew + skew @ skew / 12.0
    c = 1.0 / theta**2 - (1.0 + np.cos(theta)) / (2.0 * theta * np.sin(theta))
    return np.eye(3) + 0.5 * skew + c * skew @ skew
