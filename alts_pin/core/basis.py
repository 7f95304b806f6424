"""Meta-basis functions: per-joint kernel centres `c` and widths `σ` → basis rows `B`."""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Basis:
    """Kernel centres and widths on the phase axis, one set per joint: arrays (D, Γ)."""

    centers: np.ndarray
    widths: np.ndarray

    @property
    def n_kernels(self) -> int:
        return self.centers.shape[1]


def uniform_width(n_kernels: int) -> float:
    """Width of the maximum-entropy kernels on [0, 1]: half their spacing."""
    return 0.5 / max(n_kernels - 1, 1)


def uniform(n_joints: int, n_kernels: int) -> Basis:
    """Maximum-entropy start (Algorithm 1, line 2): equal widths, centres evenly over [0, 1]."""
    c = np.linspace(0.0, 1.0, n_kernels)
    return Basis(
        np.tile(c, (n_joints, 1)), np.full((n_joints, n_kernels), uniform_width(n_kernels))
    )


def normalized_kernels(s: np.ndarray, basis: Basis) -> np.ndarray:
    """γ_i(s) of eq. (5), (D, N+1, Γ); a log-domain softmax, so narrow kernels never give 0/0."""
    x = _exponent(s, basis)
    e = np.exp(x - x.max(axis=-1, keepdims=True))  # scipy.special.softmax's steps, in numpy
    return e / e.sum(axis=-1, keepdims=True)


def ilwr_rows(s: np.ndarray, basis: Basis) -> np.ndarray:
    """iLWR rows of eq. (2): B̄ = [γ_1 s … γ_Γ s, γ_1 … γ_Γ], shape (D, N+1, 2Γ)."""
    gamma = normalized_kernels(s, basis)
    return np.concatenate([gamma * s[None, :, None], gamma], axis=-1)


def lwr_rows(s: np.ndarray, basis: Basis) -> np.ndarray:
    """LWR rows of eqs. (1), (3): ψ_i s / Σψ, shape (D, N+1, Γ)."""
    return normalized_kernels(s, basis) * s[None, :, None]


def dominant_kernel(s: np.ndarray, basis: Basis) -> np.ndarray:
    """Index of the most active kernel at each step (PI²-DP), shape (D, N+1)."""
    return np.argmax(_exponent(s, basis), axis=-1)


def _exponent(s: np.ndarray, basis: Basis) -> np.ndarray:
    """The exponent −(s − c_i)² / (2σ_i²) of the kernels of eq. (5), (D, N+1, Γ)."""
    return -0.5 * ((s[None, :, None] - basis.centers[:, None, :]) / basis.widths[:, None, :]) ** 2
