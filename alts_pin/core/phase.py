"""Canonical systems: the phase `s(t)` and the gating `h(t)` on the task's time grid."""

import numpy as np
from scipy.special import expit


def time_grid(duration: float, dt: float) -> np.ndarray:
    """The N+1 grid times 0, dt, …, N·dt with N = round(duration / dt)."""
    return np.arange(round(duration / dt) + 1) * dt


def linear_phase(t: np.ndarray, tau: float, rho: float) -> np.ndarray:
    """iLWR phase, eq. (2): τ ṡ = 1/ϱ until s = 1, i.e. s = min(t / (ϱ τ), 1)."""
    return np.minimum(t / (rho * tau), 1.0)


def gating(t: np.ndarray, tau: float, rho: float, alpha_h: float) -> np.ndarray:
    """iLWR gating, eq. (2): h = 1 / (1 + exp(α_h (t − ϱ τ))); 0.5 where the phase reaches 1."""
    return expit(-alpha_h * (t - rho * tau))


def exponential_phase(t: np.ndarray, tau: float, alpha_s: float) -> np.ndarray:
    """LWR phase, eq. (1): τ ṡ = −α_s s from s(0) = 1, solved exactly: s = exp(−α_s t / τ)."""
    return np.exp(-alpha_s * t / tau)
