"""The learner's rollouts of one basis as an affine map of the weights and the exploration.

The DMP is linear in its forcing, and eq. (31) reads of a rollout only its forcing, q̈ of the
control steps, q at the vias and the last state. So per basis the response of those to each
weight and to each exploration parameter is integrated once (`DMP.integrate`), and a batch of
K noisy rollouts is priced by small matrix products: at K = 10, a quarter of the time per
rollout of `alts.evaluate` (docs/performance.md), the same costs to 1e-9 relative
(tests/core/test_alts.py).
"""

from dataclasses import dataclass

import numpy as np

from . import cost as cost_mod
from . import pi2
from .dmp import DMP


@dataclass(frozen=True)
class Response:
    """The learner's rollouts of one basis as an affine map (the DMP is linear in its forcing).

    Eq. (31) reads of a rollout only its forcing, q̈ of steps 0..N−1, q at the vias and the last
    state. With those (but the forcing) as the columns X (D, M), M = N + V + 2, a policy w
    has X = free + w·per_w, and its noisy rollouts X + ε·per_explore: small matrix products per
    update instead of integrating each rollout. Built once per basis, by `DMP.integrate`.
    """

    problem: object  # the alts.Problem it prices
    half_gain2: np.ndarray  # ½ (f per unit φ)² of steps 0..N−1, (D, N): eq. (31)'s forcing term
    aim: np.ndarray  # what the state columns are compared with, (D, V+2): `cost.state_aim`
    free: np.ndarray  # X of w = 0, (D, M)
    per_w: np.ndarray  # X per unit weight, (D, P, M)
    per_explore: np.ndarray  # X per unit exploration parameter, (D, n, M)
    rms: np.ndarray  # forcing RMS per unit σ of ε, (D,): `pi2.unit_rms`
    basis_step: np.ndarray  # eq. (31)'s basis term per step, summed over joints, (N,)
    basis_joint: np.ndarray  # eq. (31)'s basis term per joint, summed over steps, (D,)

    @classmethod
    def of(cls, dmp: DMP, space, problem, window: np.ndarray) -> "Response":
        """The map of `space` (an `alts.Space`) for `problem` (an `alts.Problem`); `window` is
        where the exploration's RMS is measured (`pi2.unit_rms`)."""
        n, via = dmp.n_steps, problem.targets.via_index
        rest = np.zeros((len(problem.x0), n + 1))
        free = _columns(*dmp.integrate(problem.x0, problem.goal, rest), via)
        per_w = _unit_columns(dmp, problem, space.rows)
        if space.dominant is None:  # plain PI²: ε moves the weights themselves
            per_explore = per_w
        else:
            per_explore = _unit_columns(dmp, problem, space.explore_t.transpose(0, 2, 1))
        basis_term = problem.weights.basis * space.rows_sq[:, :n]
        basis_step, basis_joint = basis_term.sum(axis=0), basis_term.sum(axis=1)
        rms = pi2.unit_rms(space.gain2, problem.scale, window)
        gain = dmp.forcing(np.ones_like(dmp.h), problem.scale)[:, :n]  # f per unit φ
        aim = cost_mod.state_aim(problem.targets)
        return cls(
            problem, 0.5 * gain * gain, aim, free, per_w, per_explore, rms, basis_step, basis_joint
        )

    def policy(self, space, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """The noiseless policy w: its φ = G·w (D, N+1), its columns X (D, M), its eq. (31)."""
        gw = (space.rows @ w[:, :, None])[..., 0]
        x = self.free + (w[:, None, :] @ self.per_w)[:, 0, :]
        return gw, x, float(self.steps(gw[None], x[None]).sum())

    def noisy(self, phi: np.ndarray, x: np.ndarray, eps: np.ndarray) -> np.ndarray:
        """Eq. (31) per step (K, N) of rollouts φ (K, D, N+1) = policy + perturbation by ε
        (K, D, n), the policy's columns being x (D, M)."""
        return self.steps(phi, self._perturbed(x, eps))

    def joints(self, phi: np.ndarray, x: np.ndarray, eps: np.ndarray) -> np.ndarray:
        """Eq. (31) per joint (K, D) of the rollouts of `noisy`: the per-joint credit's costs."""
        return self._priced(cost_mod.joint_sums, phi, self._perturbed(x, eps), self.basis_joint)

    def steps(self, phi: np.ndarray, x: np.ndarray) -> np.ndarray:
        """Eq. (31) per step, summed over joints, (K, N), of φ (K, D, N+1) and X (K, D, M)."""
        return self._priced(cost_mod.step_sums, phi, x, self.basis_step)

    def _perturbed(self, x: np.ndarray, eps: np.ndarray) -> np.ndarray:
        """The columns (K, D, M) of the policy's (x, (D, M)) rollouts perturbed by ε."""
        return (x[:, None, :] + eps.transpose(1, 0, 2) @ self.per_explore).transpose(1, 0, 2)

    def _priced(self, how, phi: np.ndarray, x: np.ndarray, basis: np.ndarray) -> np.ndarray:
        """`how` (cost.step_sums or cost.joint_sums) of φ and the columns X, basis term given."""
        n, p = self.basis_step.shape[0], self.problem
        return how(
            phi[:, :, :n],
            self.half_gain2,
            x[:, :, :n],
            x[:, :, n:],
            self.aim,
            basis,
            p.targets,
            p.weights,
        )


def _unit_columns(dmp: DMP, problem, units: np.ndarray) -> np.ndarray:
    """`_columns` of the rollout from rest of each unit φ = units[..., p] (D, N+1, P): the
    response per unit parameter, (D, P, M). A few units at a time (see `DMP.integrate`)."""
    n_joints, n_par = units.shape[0], units.shape[-1]
    zero = np.zeros(n_joints)
    out = np.empty((n_joints, n_par, dmp.n_steps + len(problem.targets.via_index) + 2))
    step = max(1, 32 // n_joints)
    for a in range(0, n_par, step):
        phi = np.moveaxis(units[..., a : a + step], -1, 0)  # (p, D, N+1)
        q, qd, qdd = dmp.integrate(zero, zero, dmp.forcing(phi, problem.scale))
        cols = _columns(q, qd, qdd, problem.targets.via_index)
        out[:, a : a + step] = cols.transpose(1, 0, 2)
    return out


def _columns(q, qd, qdd, via: np.ndarray) -> np.ndarray:
    """What eq. (31) reads of a rollout (…, D, N+1) besides its forcing: `Response`'s X."""
    n = q.shape[-1] - 1
    return np.concatenate([qdd[..., :n], q[..., via], q[..., n:], qd[..., n:]], axis=-1)
