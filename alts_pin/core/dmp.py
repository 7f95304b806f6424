"""Batched DMP rollouts on the task grid, and learning from demonstration (LfD).

Transformation system (one form everywhere, see docs/algorithm.md):
    τ_x² ẍ = α_x (β_x (g_t − x) − τ_x ẋ) + f,      f = h · B̄ w · (g − x0) = G w · (g − x0)
integrated by semi-implicit Euler from rest. The goal g_t is g from the start (the paper) or a
goal system that moves from x0 to g over the motion (`goal_system`, docs/algorithm.md §2); the
gating h is the paper's sigmoid or a ramp that holds the forcing at 0 at both ends (`gating`).
The system is linear and time-invariant in the forcing: a whole batch of rollouts is one
convolution with the step's impulse response, run in blocks of `_BLOCK` steps (small matrix
products) with the 2-state carried from block to block.
"""

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from . import basis as basis_mod
from .phase import exponential_phase, gating, linear_phase, time_grid

Kind = Literal["ilwr", "lwr"]
Gating = Literal["sigmoid", "ramp"]
GoalSystem = Literal["step", "min-jerk"]
_BLOCK = 32  # steps per block of `DMP._forced`: (N+1)·32 + 4 (N/32)² multiply-adds per rollout
_CHUNK = 16384  # values per batch of rows in `DMP.integrate` (128 KiB per temporary)


@dataclass(frozen=True)
class DMP:
    """One DMP per joint sharing a phase: the dynamics, the phase and gating on the grid."""

    kind: Kind
    duration: float
    dt: float
    tau: float  # phase time base (the paper's τ): s(t) = t / (ϱ τ)
    tau_x: float  # transformation time base: sets how fast the spring-damper settles
    alpha_x: float = 25.0
    rho: float = 0.75
    alpha_h: float = 20.0
    gating_kind: Gating = "sigmoid"  # eq. (2)'s sigmoid, or a ramp closed at both ends
    hold: float = 0.0  # ramp: seconds the gate stays closed at each end
    ramp: float = 0.0  # ramp: seconds it takes to open (and to close)
    goal_system: GoalSystem = "step"  # g_t = g from t = 0 (the paper), or a minimum-jerk goal
    alpha_s: float | None = None  # LWR's phase decay; None: α_x / 3 (Sec. II)
    t: np.ndarray = field(init=False, repr=False)
    s: np.ndarray = field(init=False, repr=False)
    h: np.ndarray = field(init=False, repr=False)
    _blocks: tuple = field(init=False, repr=False)
    _free: np.ndarray = field(init=False, repr=False)
    _last_rows: list = field(init=False, repr=False, compare=False, default_factory=list)

    def __post_init__(self):
        t = time_grid(self.duration, self.dt)
        if self.kind == "ilwr":
            s = linear_phase(t, self.tau, self.rho)
        else:  # LWR: exponential phase, α_s = α_x / 3 (Sec. II)
            s = exponential_phase(t, self.tau, self.phase_decay)
        if self.gating_kind == "ramp":
            h = ramp_gate(t, self.duration, self.hold, self.ramp)
        elif self.kind == "ilwr":
            h = gating(t, self.tau, self.rho, self.alpha_h)
        else:  # LWR has no gating: s itself decays
            h = np.ones_like(t)
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "s", s)
        object.__setattr__(self, "h", h)
        object.__setattr__(self, "_blocks", self._block_maps())
        object.__setattr__(self, "_free", self._unit_free_response())

    @property
    def phase_decay(self) -> float:
        """α_s of LWR's phase τ ṡ = −α_s s."""
        return self.alpha_x / 3.0 if self.alpha_s is None else self.alpha_s

    @property
    def beta_x(self) -> float:
        return self.alpha_x / 4.0  # critical damping

    @property
    def n_steps(self) -> int:
        return len(self.t) - 1

    @property
    def stiffness(self) -> float:
        """k of ẍ = −k (x − g) − c ẋ + f / τ_x²."""
        return self.alpha_x * self.beta_x / self.tau_x**2

    @property
    def damping(self) -> float:
        return self.alpha_x / self.tau_x

    def _step(self) -> tuple[np.ndarray, np.ndarray]:
        """One semi-implicit Euler step as a linear map of z = (e, ẋ), e = x − g, and u = f/τ_x²:
        z_{i+1} = Φ z_i + γ u_i (ẋ_{i+1} = ẋ_i + dt ẍ_i, e_{i+1} = e_i + dt ẋ_{i+1})."""
        k, c, dt = self.stiffness, self.damping, self.dt
        phi = np.array([[1 - k * dt * dt, dt * (1 - c * dt)], [-k * dt, 1 - c * dt]])
        return phi, np.array([dt * dt, dt])

    def _block_maps(self) -> tuple[np.ndarray, ...]:
        """The maps of `_forced` for blocks of L = _BLOCK steps, nb blocks covering N+1:
        T (L, L) input → e within a block, W (L, 2) input → state at the next block's start,
        C (L, 2) block-start state → e, S (2 nb, 2 nb) block inputs → every block-start state."""
        phi, gam = self._step()
        L, nb = _BLOCK, -(-(self.n_steps + 1) // _BLOCK)
        powers = [np.eye(2)]
        for _ in range(L):
            powers.append(phi @ powers[-1])
        impulse = np.array([0.0] + [(powers[m - 1] @ gam)[0] for m in range(1, L)])  # h_0..h_L−1
        idx = np.arange(L)
        T = np.where(idx[:, None] > idx[None, :], impulse[np.abs(idx[:, None] - idx[None, :])], 0.0)
        W = np.array([powers[L - 1 - j] @ gam for j in range(L)])
        C = np.array([p[0] for p in powers[:L]])
        S = np.zeros((2 * nb, 2 * nb))
        carry = np.eye(2)  # A^(b − 1 − b′), A = Φ^L
        for lag in range(1, nb):
            for b in range(lag, nb):
                S[2 * (b - lag) : 2 * (b - lag) + 2, 2 * b : 2 * b + 2] = carry.T
            carry = powers[L] @ carry
        return T.T.copy(), W, C.T.copy(), S

    def _forced(self, u: np.ndarray) -> np.ndarray:
        """e = x − g of the forced response to u (B, N+1) from e = 0 at rest, (B, N+1): per block,
        the input's own response (U Tᵀ) plus that of the state the earlier blocks left (Z Cᵀ)."""
        Tt, W, Ct, S = self._blocks
        n, L = u.shape[-1], Tt.shape[0]
        nb = S.shape[0] // 2
        U = np.zeros((u.shape[0] * nb, L))  # one row per (rollout, block): 2-D products
        U.reshape(-1, nb * L)[:, :n] = u
        Z = (U @ W).reshape(-1, 2 * nb) @ S  # every block-start state, (B, 2 nb)
        e = U @ Tt + Z.reshape(-1, 2) @ Ct
        return e.reshape(-1, nb * L)[:, :n]

    # --- basis -------------------------------------------------------------------------------
    def initial_basis(self, n_joints: int, n_kernels: int) -> basis_mod.Basis:
        """Evenly spread kernels over the transient t ∈ [0, ϱτ] (maximum entropy)."""
        if self.kind == "ilwr":
            return basis_mod.uniform(n_joints, n_kernels)
        # LWR: centres at the phase of evenly spaced times; widths half the gap to a neighbour
        c = exponential_phase(
            np.linspace(0, self.rho * self.tau, n_kernels), self.tau, self.phase_decay
        )
        gaps = np.abs(np.diff(c))
        sigma = 0.5 * np.append(gaps, gaps[-1]) if n_kernels > 1 else np.array([0.5])
        return basis_mod.Basis(np.tile(c, (n_joints, 1)), np.tile(sigma, (n_joints, 1)))

    def rows(self, b: basis_mod.Basis) -> np.ndarray:
        """Control rows G = h·B̄ (the matrix multiplying w in eq. 8), shape (D, N+1, P); the
        last basis's are kept (a plan asks for its initial basis's several times)."""
        last = self._last_rows
        if last and last[0] is b:
            return last[1]
        bar = (
            basis_mod.ilwr_rows(self.s, b) if self.kind == "ilwr" else basis_mod.lwr_rows(self.s, b)
        )
        rows = self.h[None, :, None] * bar
        rows.setflags(write=False)  # shared: nobody may write into it
        last[:] = [b, rows]
        return rows

    def forcing(self, phi: np.ndarray, scale: np.ndarray) -> np.ndarray:
        """The forcing f = h·B̄·θ·(g − x0) of basis values φ = G·θ (…, D, N+1), G = h·B̄ already
        gated, for scale (g − x0) (D,): f = φ·scale, the gating applied once (eq. 8)."""
        return phi * scale[:, None]

    def goal_forcing(self, x0: np.ndarray, g: np.ndarray) -> np.ndarray | None:
        """The drive α_x β_x (g_t − g) (D, N+1) that turns the fixed goal g of the integrator into
        the goal system's g_t; None for the paper's step goal (g_t = g)."""
        if self.goal_system == "step":
            return None
        g = np.asarray(g, float)
        return (
            self.alpha_x * self.beta_x * (minimum_jerk(x0, g, self.t, self.duration) - g[:, None])
        )

    def transient(self) -> np.ndarray:
        """Mask of the grid steps in the transient t < ϱτ (where the phase still moves)."""
        return self.t < self.rho * self.tau

    # --- rollouts ----------------------------------------------------------------------------
    def integrate(self, x0: np.ndarray, g: np.ndarray, f: np.ndarray):
        """Trajectories for forcing f (..., D, N+1): q, qd, qdd, same shape, q[..., 0] = x0."""
        x0, g = np.asarray(x0, float), np.asarray(g, float)
        rows = f.reshape(-1, f.shape[-1])  # one row per rollout and joint
        start = np.broadcast_to(x0, f.shape[:-1]).reshape(-1)
        offset = np.broadcast_to(x0 - g, f.shape[:-1]).reshape(-1)
        q, qd, qdd = (np.empty(rows.shape) for _ in range(3))
        # a few rows at a time: temporaries of ≤ _CHUNK values stay in cache, and no large
        # temporary is freed and mapped again (on this machine ~1.4 µs per 4 KiB page)
        step = max(1, _CHUNK // rows.shape[-1])
        for a in range(0, len(rows), step):
            i = slice(a, a + step)
            self._integrate_rows(start[i], offset[i], rows[i], q[i], qd[i], qdd[i])
        return q.reshape(f.shape), qd.reshape(f.shape), qdd.reshape(f.shape)

    def _integrate_rows(self, x0, offset, f, q, qd, qdd) -> None:
        """`integrate` of rows f (B, N+1) starting at x0 (B,) with x0 − g = offset (B,), into
        q, qd, qdd (B, N+1)."""
        u = f / self.tau_x**2
        # forced response from e = 0 at rest; u[:, N] does not enter (h_0 = 0: one-step delay)
        e = self._forced(u)
        e += offset[:, None] * self._free
        # written from x0 so that q[:, 0] is the start exactly, not g + (x0 − g)
        np.subtract(e, offset[:, None], out=q)
        q += x0[:, None]
        qd[:, 0] = 0.0
        np.subtract(q[:, 1:], q[:, :-1], out=qd[:, 1:])  # exact inverse of e_i+1 = e_i + dt ẋ_i+1
        qd[:, 1:] /= self.dt
        np.subtract(qd[:, 1:], qd[:, :-1], out=qdd[:, :-1])
        qdd[:, :-1] /= self.dt
        qdd[:, -1] = -self.stiffness * e[:, -1] - self.damping * qd[:, -1] + u[:, -1]

    def _unit_free_response(self) -> np.ndarray:
        """x − g with no forcing from x − g = 1 at rest, (N+1,); linear in the initial offset."""
        k, c, dt = self.stiffness, self.damping, self.dt
        e = np.empty(self.n_steps + 1)
        x, v = 1.0, 0.0
        e[0] = x
        for i in range(self.n_steps):
            v += dt * (-k * x - c * v)
            x += dt * v
            e[i + 1] = x
        return e


def ramp_gate(t: np.ndarray, duration: float, hold: float, ramp: float) -> np.ndarray:
    """A gate closed for `hold` s at each end that opens (and closes) over `ramp` s as the
    minimum-jerk blend, so the forcing and its first two derivatives start and end at 0."""
    rise = _blend((t - hold) / ramp) if ramp > 0 else (t >= hold).astype(float)
    fall = _blend((duration - t - hold) / ramp) if ramp > 0 else (duration - t >= hold) * 1.0
    return rise * fall


def _blend(u: np.ndarray) -> np.ndarray:
    """10u³ − 15u⁴ + 6u⁵ on [0, 1], 0 before and 1 after: the minimum-jerk step."""
    u = np.clip(u, 0.0, 1.0)
    return 10 * u**3 - 15 * u**4 + 6 * u**5


def minimum_jerk(x0: np.ndarray, g: np.ndarray, t: np.ndarray, duration: float) -> np.ndarray:
    """Minimum-jerk positions x0 → g over `duration`, (D, len(t)): the default demonstration."""
    blend = _blend(t / duration)
    return np.asarray(x0)[:, None] + (np.asarray(g) - np.asarray(x0))[:, None] * blend


def demo_derivatives(q: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """ẋ, ẍ of a demonstration on the grid by the same differences the integrator uses."""
    qd = np.zeros_like(q)
    qd[:, 1:] = np.diff(q, axis=-1) / dt
    qdd = np.zeros_like(q)
    qdd[:, :-1] = np.diff(qd, axis=-1) / dt
    return qd, qdd


def target_forcing(dmp: DMP, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, g: np.ndarray):
    """Forcing that makes the transformation system follow (q, qd, qdd) exactly, (D, N+1)."""
    g = np.asarray(g)[:, None]
    return dmp.tau_x**2 * qdd - dmp.alpha_x * (dmp.beta_x * (g - q) - dmp.tau_x * qd)


def fit_weights(rows: np.ndarray, f: np.ndarray, scale: np.ndarray, ridge: float) -> np.ndarray:
    """LfD by regularized least squares: argmin_w Σ_t (G_t w · scale − f_t)² + λ |w|², (D, P).

    λ is `ridge` times the mean diagonal of GᵀG, so it means the same for any basis. Joints with
    scale 0 (no forcing) get w = 0.
    """
    G = rows[:, :-1, :] * scale[:, None, None]  # steps 0..N−1 move the trajectory
    gram = np.einsum("dtp,dtq->dpq", G, G)
    lam = ridge * np.maximum(np.einsum("dpp->d", gram) / gram.shape[-1], 1e-300)
    eye = np.eye(gram.shape[-1])
    rhs = np.einsum("dtp,dt->dp", G, f[:, :-1])
    w = np.linalg.solve(gram + lam[:, None, None] * eye, rhs[..., None])[..., 0]
    return np.where((scale != 0)[:, None], w, 0.0)
