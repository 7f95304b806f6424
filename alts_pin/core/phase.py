"""Canonical systems: the phase `s(t)` and the gating `h(t)` on the task's time grid."""

import math

import numpy as np


def time_grid(duration: float, dt: float) -> np.ndarray:
    """The N+1 grid times 0, dt, …, N·dt with N = round(duration / dt)."""
    return np.arange(round(duration / dt) + 1) * dt


def linear_phase(t: np.ndarray, tau: float, rho: float) -> np.ndarray:
    """iLWR phase, eq. (2): τ ṡ = 1/ϱ until s = 1, i.e. s = min(t / (ϱ τ), 1)."""
    return np.minimum(t / (rho * tau), 1.0)


def gating(t: np.ndarray, tau: float, rho: float, alpha_h: float) -> np.ndarray:
    """iLWR gating, eq. (2): h = 1 / (1 + exp(α_h (t − ϱ τ))); 0.5 where the phase reaches 1."""
    # scipy.special.expit's formula with the C library's exp, element by element: the same bits
    # as expit without importing scipy.special (start-up), for a once-per-DMP cost of ~0.1 µs/step
    x = np.asarray(-alpha_h * (np.asarray(t, float) - rho * tau))
    return np.array([_expit(v) for v in x.ravel().tolist()], dtype=float).reshape(x.shape)


def _expit(v: float) -> float:
    try:
        return 1.0 / (1.0 + math.exp(-v))
    except OverflowError:  # exp(−v) beyond the float range: expit gives 1 / (1 + inf) = 0
        return 0.0


def exponential_phase(t: np.ndarray, tau: float, alpha_s: float) -> np.ndarray:
    """LWR phase, eq. (1): τ ṡ = −α_s s from s(0) = 1, solved exactly: s = exp(−α_s t / τ)."""
    return np.exp(-alpha_s * t / tau)
