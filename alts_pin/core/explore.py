"""Exploration that adapts: a covariance per joint over the exploration parameters (PI²-CMA).

Stulp & Sigaud, "Path Integral Policy Improvement with Covariance Matrix Adaptation" (ICML
2012): after each update the covariance moves towards the probability-weighted covariance of
the samples about the mean they were drawn around, Σ ← (1 − c) Σ + c Σ_k P_k ε_k ε_kᵀ. A slow
rate c (PI²-CMA's own is c = 1) keeps it from collapsing onto the one or two rollouts that carry
the weight at K = 10; the eigenvalues are clipped to [floor, cap] × σ₀², σ₀ the initial level,
every `CLIP_EVERY` updates (an eigendecomposition is 20× a Cholesky factor here; in between Σ is a
convex mix of positive definite matrices, so it stays positive definite).
"""

from dataclasses import dataclass, replace

import numpy as np

CLIP_EVERY = 10
SUCCESS = 0.2  # the success rule's target: a fifth of the rollouts beat the policy
STEP_DAMPING = 3.0  # all fail: × 0.92 per update; all succeed: × 1.4
STEP_MIN, STEP_MAX = 1e-4, 10.0


@dataclass(frozen=True)
class Exploration:
    """Per joint d, ε_d ~ N(0, Σ_d): `factor` (D, n, n) with factor factorᵀ = Σ, and σ₀² (D,)."""

    cov: np.ndarray  # Σ, (D, n, n)
    factor: np.ndarray  # a square root of Σ: ε = factor z
    base: np.ndarray  # σ₀² per joint, what the floor and the cap are relative to
    age: int = 0  # updates since the eigenvalues were last clipped
    step: np.ndarray | None = None  # a step size per block (`stepped`); None: 1

    @classmethod
    def isotropic(cls, sigma: np.ndarray, n: int) -> "Exploration":
        """Σ_d = σ_d² I: the paper's exploration, the starting point of the adaptation."""
        eye = np.eye(n)
        return cls(sigma[:, None, None] ** 2 * eye, sigma[:, None, None] * eye, sigma**2)

    def sample(self, rng: np.random.Generator, k: int, level: float = 1.0) -> np.ndarray:
        """k samples ε (k, D, n), scaled by `level` (the annealing schedule, 1 without)."""
        z = rng.standard_normal((len(self.base), k, self.cov.shape[-1]))
        eps = level * (z @ self.factor.transpose(0, 2, 1)).transpose(1, 0, 2)
        return eps if self.step is None else eps * self.step[None, :, None]

    def stepped(self, success: np.ndarray) -> "Exploration":
        """The step size moved by the success rule of evolution strategies (Rechenberg's 1/5):
        up where more than a fifth of the new rollouts beat the policy, down where fewer did,
        per block (`success` (B,) the fractions), within [STEP_MIN, STEP_MAX]."""
        step = np.ones(len(self.base)) if self.step is None else self.step
        factor = np.exp((success - SUCCESS) / ((1.0 - SUCCESS) * STEP_DAMPING))
        return replace(self, step=np.clip(step * factor, STEP_MIN, STEP_MAX))

    def adapted(
        self, eps: np.ndarray, P: np.ndarray, rate: float, floor: float, cap: float
    ) -> "Exploration":
        """Σ moved by `rate` towards Σ_k P_k,d ε_k,d ε_k,dᵀ (eps (K, D, n), P (K, D) summing to 1
        per joint); its eigenvalues clipped to [floor, cap] × σ₀² every `CLIP_EVERY` updates."""
        if self.step is not None:  # Σ learns the shape; the step size is apart
            eps = eps / self.step[None, :, None]
        e = eps.transpose(1, 0, 2)  # (D, K, n)
        target = (e * P.T[:, :, None]).transpose(0, 2, 1) @ e
        cov = (1.0 - rate) * self.cov + rate * target
        still = self.base <= 0  # joints that cannot move keep Σ = 0
        if self.age + 1 < CLIP_EVERY:
            factor = np.linalg.cholesky(cov + still[:, None, None] * np.eye(cov.shape[-1]))
            factor[still] = 0.0
            return Exploration(cov, factor, self.base, self.age + 1, self.step)
        vals, vecs = np.linalg.eigh(cov)
        b = self.base[:, None]
        factor = vecs * np.sqrt(np.clip(vals, floor * b, cap * b))[:, None, :]
        return Exploration(factor @ factor.transpose(0, 2, 1), factor, self.base, 0, self.step)

    def rescaled(self, sigma: np.ndarray, n: int) -> "Exploration":
        """Isotropic on another basis (σ per joint, n parameters), at the level this one has
        reached: Σ' = (tr Σ / (n σ₀²)) σ² I, so a new basis starts where the old one explores."""
        old_n = self.cov.shape[-1]
        ratio = np.divide(
            np.trace(self.cov, axis1=1, axis2=2),
            old_n * self.base,
            out=np.zeros_like(self.base),
            where=self.base > 0,
        )
        fresh = Exploration.isotropic(sigma * np.sqrt(ratio), n)
        return Exploration(fresh.cov, fresh.factor, sigma**2, 0, self.step)
