"""The policies that meet a cost's constraints: per joint, the weights w = w_p + Z z whose rollout
holds every constraint residual at 0 (exact vias, an end at rest).

The rollout is affine in w (`core/response.py`), so each constraint residual is C w + c₀ per
joint: an affine subspace of the weights. `Constraints` projects onto it and maps coordinates
z of its null space (orthonormal Z) to weights, so a learner that explores along Z meets the
constraints with every rollout, and an exact solve is a least-squares problem in z.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import TaskError
from .terms import Residual

#: Singular values of C below this fraction of the largest count as zero: the constraint rows of
#: a joint must be independent, or the task asks for what the policy cannot do.
RANK_TOL = 1e-9


@dataclass(frozen=True)
class Constraints:
    """Per joint d: rows C_d (R, P) and offsets c_d (R,) with residual C_d w_d + c_d, C⁺ (P, R)
    and an orthonormal basis Z_d (P, n) of C_d's null space, n = P − R."""

    rows: np.ndarray
    offset: np.ndarray
    pinv: np.ndarray
    null: np.ndarray

    @classmethod
    def of(cls, affine: dict[str, np.ndarray], residuals: list[Residual]) -> Constraints:
        """From the affine signals {name: (D, S, 1+P)} (column 0 the response at w = 0) at the
        steps the residuals read (`affine[name]` holds exactly those steps in order)."""
        blocks = []
        for r in residuals:
            a = affine[(r.signal, tuple(np.asarray(r.steps).tolist()))]
            b = a.copy()
            if r.target is not None:
                b[..., 0] -= np.asarray(r.target).T
            blocks.append(r.scale * b)
        m = np.concatenate(blocks, axis=1)  # (D, R, 1+P)
        rows, offset = m[..., 1:], m[..., 0]
        u, s, vt = np.linalg.svd(rows, full_matrices=True)  # rows (D, R, P): vt (D, P, P)
        n_par = rows.shape[2]
        keep = s > RANK_TOL * s[:, :1]
        rank = int(keep.sum(axis=1).max())  # a joint with fewer keeps the others' null space
        inv = np.where(keep, 1.0 / np.where(keep, s, 1.0), 0.0)
        # dependent rows (a step too coarse for the spring: q_N then fixes q̇_N) are fine when
        # they agree; rows the weights cannot meet, or too many of them, are the task's fault
        meets = np.einsum("drk,dk,dk->dr", u[..., : s.shape[1]], keep, np.einsum(
            "drk,dr->dk", u[..., : s.shape[1]], offset))  # fmt: skip
        far = np.abs(meets - offset).max(axis=1) > 1e-9 * (1 + np.abs(offset).max(axis=1))
        if rank >= n_par or far.any():
            raise TaskError(
                f"the policy cannot meet its {rows.shape[1]} constraints (vias, end at rest) "
                f"with {n_par} weights per joint: use more kernels (--basis), soft vias "
                "(--set vias=soft) or move the via points away from the ends of the motion"
            )
        pinv = np.einsum("dpr,dr,dsr->dps", vt[:, : s.shape[1]].transpose(0, 2, 1), inv, u)
        null = np.ascontiguousarray(vt[:, rank:].transpose(0, 2, 1))
        return cls(rows, offset, pinv, null)

    @property
    def n_free(self) -> int:
        """Free parameters per joint, n = P − R."""
        return self.null.shape[-1]

    def residual(self, w: np.ndarray) -> np.ndarray:
        """C w + c per joint, (D, R): 0 where w meets the constraints."""
        return np.einsum("drp,dp->dr", self.rows, w) + self.offset

    def project(self, w: np.ndarray) -> np.ndarray:
        """The nearest weights (D, P) that meet the constraints: w − C⁺ (C w + c)."""
        return w - np.einsum("dpr,dr->dp", self.pinv, self.residual(w))

    def lift(self, z: np.ndarray) -> np.ndarray:
        """Weights Z z (…, D, P) of null-space coordinates z (…, D, n)."""
        return np.einsum("dpn,...dn->...dp", self.null, z)

    def coords(self, dw: np.ndarray) -> np.ndarray:
        """Null-space coordinates Zᵀ dw (…, D, n) of a weight change in the null space."""
        return np.einsum("dpn,...dp->...dn", self.null, dw)
