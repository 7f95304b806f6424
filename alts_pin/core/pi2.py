"""PI² (eqs. 15–20) and PI²-DP: exploration noise, path probabilities and the weight update.

A rollout k is described by its basis value φ_k,t = G_t θ_k,t per joint and step (the forcing
divided by (g − x0)), where θ_k,t = w + ε_k,t may vary in time (PI²-DP). Everything the update
needs follows from φ, the rows G and the current w, so reused rollouts from an earlier update
need no special case.
"""

from dataclasses import dataclass

import numpy as np


def sample(rng: np.random.Generator, k: int, sigma: np.ndarray, n: int) -> np.ndarray:
    """ε ~ N(0, σ_d²) per rollout, joint and parameter: (K, D, n)."""
    return rng.standard_normal((k, len(sigma), n)) * sigma[None, :, None]


def dual_coefficients(rows: np.ndarray, dominant: np.ndarray) -> np.ndarray:
    """G_t,i* + G_t,i*+Γ: how one shared ε on A_i* and B_i* moves φ at step t, (D, N+1)."""
    n_k = rows.shape[-1] // 2
    a = np.take_along_axis(rows[..., :n_k], dominant[..., None], axis=-1)[..., 0]
    b = np.take_along_axis(rows[..., n_k:], dominant[..., None], axis=-1)[..., 0]
    return a + b


def perturbation(
    rows: np.ndarray,
    eps: np.ndarray,
    dominant: np.ndarray | None = None,
    coef: np.ndarray | None = None,
    explore_t: np.ndarray | None = None,
) -> np.ndarray:
    """Change of φ by the noise, (K, D, N+1).

    PI²-DP (dominant given, eps (K, D, Γ)): at step t only the most active kernel i* is
    perturbed, A_i* and B_i* by the same ε_i*. Plain PI² (eps (K, D, P)): ε on every weight,
    constant over the rollout. `coef` is `dual_coefficients(rows, dominant)` if already known;
    `explore_t`, `exploration_rows(...)` as (D, n, N+1), makes it one matmul per joint (the
    same numbers: in PI²-DP each step's row has a single non-zero, so the sum is exact).
    """
    if explore_t is not None:
        return (eps.transpose(1, 0, 2) @ explore_t).transpose(1, 0, 2)
    if dominant is None:
        return np.einsum("dtp,kdp->kdt", rows, eps)
    if coef is None:
        coef = dual_coefficients(rows, dominant)
    idx = np.broadcast_to(dominant[None], (eps.shape[0], *dominant.shape))
    return np.take_along_axis(eps, idx, axis=-1) * coef[None]


def exploration_gain(rows: np.ndarray, dominant: np.ndarray | None = None) -> np.ndarray:
    """E[δφ²] per unit variance of ε, per joint and step, (D, N+1): fixed for one basis."""
    if dominant is None:
        return np.einsum("dtp,dtp->dt", rows, rows)  # E[(G ε)²] = σ² |G|²
    return dual_coefficients(rows, dominant) ** 2


def exploration_rows(
    rows: np.ndarray, dominant: np.ndarray | None = None, coef: np.ndarray | None = None
) -> np.ndarray:
    """δφ per unit of each exploration parameter, (D, N+1, n): `perturbation` is δφ = E ε.

    Plain PI²: the rows themselves. PI²-DP: ε_i moves step t by coef_t where i*(t) = i, else 0.
    """
    if dominant is None:
        return rows
    if coef is None:
        coef = dual_coefficients(rows, dominant)
    n_k = rows.shape[-1] // 2
    return (dominant[..., None] == np.arange(n_k)) * coef[..., None]


def unit_rms(gain2: np.ndarray, scale: np.ndarray, window: np.ndarray) -> np.ndarray:
    """RMS forcing perturbation over `window` per unit σ of ε, per joint (D,): fixed per basis."""
    return np.sqrt(gain2[:, window].mean(axis=-1)) * np.abs(scale)


def noise_sigma(
    gain2: np.ndarray,
    scale: np.ndarray,
    window: np.ndarray,
    rms_forcing: float,
) -> np.ndarray:
    """Per-joint σ of ε that gives the forcing an RMS perturbation `rms_forcing` over `window`.

    `gain2` is `exploration_gain` of the basis. This is the fair protocol: the same
    forcing-space exploration for every method and basis, whatever a weight means there.
    Joints with scale 0 cannot be moved and get σ = 0.
    """
    return sigma_for(unit_rms(gain2, scale, window), rms_forcing)


def sigma_for(rms: np.ndarray, rms_forcing: float) -> np.ndarray:
    """`noise_sigma` from the basis's `unit_rms`: σ = rms_forcing / rms, 0 where rms = 0."""
    return np.divide(rms_forcing, rms, out=np.zeros_like(rms), where=rms > 0)


def probabilities(S: np.ndarray, eliteness: float) -> np.ndarray:
    """Eq. (19) with PI²'s normalisation: softmax over rollouts of −h_e (S − min S)/(max − min)."""
    lo = S.min(axis=0)
    span = S.max(axis=0) - lo
    span[span <= 0] = 1.0
    e = S - lo
    e *= -eliteness / span
    np.exp(e, out=e)
    e /= e.sum(axis=0)
    return e


def cost_to_go(step_cost: np.ndarray) -> np.ndarray:
    """S_k,i = Σ_{j ≥ i} r_k,j (eq. 15 without the ln|H| term, equal for all rollouts), (K, N)."""
    return np.cumsum(step_cost[:, ::-1], axis=1)[:, ::-1]


@dataclass(frozen=True)
class UpdateMaps:
    """What eqs. (16)–(20) take from the rows alone, for rows (D, N+1, P) and N steps: fixed for
    one basis, so computed once per basis (`update_maps`), not per update."""

    g2: np.ndarray  # |G_t|², (D, N)
    twg: np.ndarray  # (N − t) G_t ∘ G_t, (D, N, P): eq. (20)'s weights times the projection's G
    den: np.ndarray  # Σ_t (N − t) G_t, (D, P)


def update_maps(rows: np.ndarray, n: int) -> UpdateMaps:
    """`UpdateMaps` of rows (D, N+1, P) for an update over the first n steps."""
    G = rows[:, :n, :]
    tw = (n - np.arange(n))[None, :, None] * G  # (N − t) G_t, eq. (20)
    return UpdateMaps(np.einsum("dtp,dtp->dt", G, G), tw * G, tw.sum(axis=1))


def update(
    rows: np.ndarray,
    phi: np.ndarray,
    w: np.ndarray,
    P: np.ndarray,
    maps: UpdateMaps | None = None,
    gw: np.ndarray | None = None,
) -> np.ndarray:
    """Δw of eqs. (16)–(20) for rows (D, N+1, P), φ (K, D, N+1), w (D, P), P (K, N).

    Per step, the probability-weighted projected correction (eqs. 16, 18):
    δw_t = Σ_k P_k,t M_t (θ_k,t − w) with M_t = G_tᵀ G_t / (G_t G_tᵀ)  (R = I), and
    G_t (θ_k,t − w) = φ_k,t − G_t w. Then the time average of eq. (20), weights (N − t) G_t.
    `maps` (`update_maps(rows, N)`) and `gw` (G w, (D, N+1)) are computed here if not given.
    """
    n = P.shape[1]
    if maps is None:
        maps = update_maps(rows, n)
    if gw is None:
        gw = np.einsum("dtp,dp->dt", rows, w)
    resid = phi[:, :, :n] - gw[None, :, :n]
    a = np.einsum("kt,kdt->dt", P, resid)
    a = np.divide(a, maps.g2, out=np.zeros_like(a), where=maps.g2 > 1e-300)
    num = (a[:, None, :] @ maps.twg)[:, 0, :]  # Σ_t (N − t) G_t ∘ G_t δ_t, one matmul per joint
    return np.divide(num, maps.den, out=np.zeros_like(num), where=maps.den > 1e-300)
