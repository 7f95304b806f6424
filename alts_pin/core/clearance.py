"""Clearance as a term of the cost: a smooth penalty on the signed distances of the robot's links
to the obstacles and to each other below a margin, at a coarse set of steps.

    w Σ_s Σ_p max(0, margin − d_p(q_s))²,   each step s charged to step s − 1,

with d (m) the distances the library computes for planned-joint values (`distances`: (B, D) →
(B, P); `evaluate`: (B, D) → (d (B, P), ∂d/∂q (B, P, D))), never a Pinocchio object. It couples
the joints and is not quadratic in the weights; its residuals √w·max(0, margin − d) and their
Jacobian in q serve the Gauss–Newton reference (`core/gauss_newton.py`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .terms import AtSteps

Distances = Callable[[np.ndarray], np.ndarray]
Evaluate = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class Clearance(AtSteps):
    """The penalty at steps `at` (S,) below `margin` (m), `weight` per m²."""

    margin: float = 0.03
    distances: Distances | None = field(default=None, repr=False, compare=False)
    evaluate: Evaluate | None = field(default=None, repr=False, compare=False)

    name = "clearance"

    def _per_via(self, q: np.ndarray) -> np.ndarray:
        """The penalty of each checked step, (…, S), of planned-joint values q (…, D, S)."""
        lead, d, s = q.shape[:-2], q.shape[-2], q.shape[-1]
        flat = np.moveaxis(q, -1, -2).reshape(-1, d)  # (… · S, D): one batch for the library
        short = np.maximum(self.margin - self.distances(flat), 0.0)
        return self.weight * np.einsum("bp,bp->b", short, short).reshape(*lead, s)

    def gauss_newton(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Weighted residuals r (A,) and their Jacobian in q (A, D, S) at the planned joints'
        values q (D, S), one row per (step, pair) closer than the margin (the others are 0):
        |r|² is the term."""
        d_, s = q.shape
        dist, jac = self.evaluate(q.T)  # (S, P), (S, P, D)
        step, pair = np.nonzero(dist < self.margin)
        if not len(step):  # all clear: one zero row (callers reshape by the row count)
            return np.zeros(1), np.zeros((1, d_, s))
        root = np.sqrt(self.weight)
        out = np.zeros((len(step), d_, s))
        out[np.arange(len(step)), :, step] = -root * jac[step, pair]
        return root * (self.margin - dist[step, pair]), out
