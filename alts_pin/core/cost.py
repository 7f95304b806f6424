"""The cost of eq. (31), per term, per time step and per joint.

Control steps j = 0..N−1 carry the running terms; a state cost (via point, terminal) is charged
to the step whose control produced that state (state j+1 → step j), so the cost-to-go from
step i sums exactly what the controls from i on can still change (PI², eq. 15).
"""

from dataclasses import dataclass

import numpy as np

TERMS = ("acceleration", "forcing", "via", "terminal", "basis")


@dataclass(frozen=True)
class CostWeights:
    """Weights of eq. (31)."""

    acceleration: float = 1e3
    via: float = 1e10
    terminal: float = 1e3
    basis: float = 0.1


@dataclass(frozen=True)
class Targets:
    """What eq. (31) measures against: goal (D,), via state indices (V,) and values (V, D)."""

    goal: np.ndarray
    via_index: np.ndarray
    via_q: np.ndarray


def step_costs(
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    f: np.ndarray,
    rows_sq: np.ndarray,
    targets: Targets,
    weights: CostWeights = CostWeights(),
) -> dict[str, np.ndarray]:
    """Every term of eq. (31) per control step, each of shape (..., D, N).

    q, qd, qdd, f: (..., D, N+1); rows_sq: |B_j|² per joint and step, (D, N+1).
    """
    n = q.shape[-1] - 1
    terms = {
        "acceleration": 0.5 * weights.acceleration * qdd[..., :n] ** 2,
        "forcing": 0.5 * f[..., :n] ** 2,
        "via": np.zeros_like(q[..., :n]),
        "terminal": np.zeros_like(q[..., :n]),
        "basis": np.broadcast_to(weights.basis * rows_sq[:, :n], q[..., :n].shape),
    }
    for m, v in zip(targets.via_index, targets.via_q, strict=True):
        terms["via"][..., m - 1] += weights.via * (q[..., m] - v) ** 2
    terms["terminal"][..., n - 1] = weights.terminal * (
        qd[..., n] ** 2 + (q[..., n] - targets.goal) ** 2
    )
    return terms


def totals(terms: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Each term summed over joints and steps: shape (...) per term."""
    return {k: v.sum(axis=(-2, -1)) for k, v in terms.items()}


def per_step(terms: dict[str, np.ndarray]) -> np.ndarray:
    """All terms summed over joints, per control step: (..., N) — what PI² needs."""
    return sum(v.sum(axis=-2) for v in terms.values())


def step_sums(
    phi: np.ndarray,
    half_gain2: np.ndarray,
    qdd: np.ndarray,
    state: np.ndarray,
    aim: np.ndarray,
    basis_step: np.ndarray,
    targets: Targets,
    weights: CostWeights = CostWeights(),
) -> np.ndarray:
    """`per_step(step_costs(...))` from only what eq. (31) reads, (K, N): the learner's form.

    phi: (K, D, N), the basis values of steps 0..N−1, whose forcing is f = gain·φ, half_gain2 =
    ½ gain² (D, N); qdd: (K, D, N); state: (K, D, V+2), q at each via state, then q_N and q̇_N,
    compared with aim (`state_aim`); basis_step: (N,), the basis term per step summed over joints.
    """
    n, n_via = phi.shape[-1], len(targets.via_index)
    out = np.einsum("kdt,kdt,dt->kt", phi, phi, half_gain2)  # ½ f², one pass
    out += (0.5 * weights.acceleration) * np.einsum("kdt,kdt->kt", qdd, qdd)
    r = state - aim
    per = np.einsum("kdm,kdm->km", r, r)  # (K, V+2): each via, then the two terminal terms
    for j, m in enumerate(targets.via_index):  # one via per state: no `+=` lost to duplicates
        out[:, m - 1] += weights.via * per[:, j]
    out[:, n - 1] += weights.terminal * (per[:, n_via] + per[:, n_via + 1])
    out += basis_step
    return out


def joint_sums(
    phi: np.ndarray,
    half_gain2: np.ndarray,
    qdd: np.ndarray,
    state: np.ndarray,
    aim: np.ndarray,
    basis_joint: np.ndarray,
    targets: Targets,
    weights: CostWeights = CostWeights(),
) -> np.ndarray:
    """Eq. (31) of each rollout per joint, (K, D), from what `step_sums` reads (the joints
    separate: the dynamics and every term are per joint); basis_joint: its basis term (D,)."""
    n_via = len(targets.via_index)
    out = np.einsum("kdt,kdt,dt->kd", phi, phi, half_gain2)
    out += (0.5 * weights.acceleration) * np.einsum("kdt,kdt->kd", qdd, qdd)
    r = state - aim
    r2 = r * r
    out += weights.via * r2[:, :, :n_via].sum(axis=-1)
    out += weights.terminal * (r2[:, :, n_via] + r2[:, :, n_via + 1])
    return out + basis_joint


def state_aim(targets: Targets) -> np.ndarray:
    """What each state column (each via, then q_N and q̇_N) is compared with, (D, V+2)."""
    n_via = len(targets.via_index)
    aim = np.zeros((len(targets.goal), n_via + 2))
    aim[:, :n_via], aim[:, n_via] = targets.via_q.T, targets.goal
    return aim
