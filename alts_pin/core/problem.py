"""The core's shared types: the task as the core sees it (`Problem`), what a cost's terms read of a
batch of rollouts (`Signals`, `Layout`), a batch of rollouts (`Rollouts`) and a run's record
(`Update`, `BasisTrial`, `Learned`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .basis import Basis

if TYPE_CHECKING:  # the types only: cost imports the terms, which import this module
    from .cost import Cost
    from .optimum import Optimum


@dataclass(frozen=True)
class Bounds:
    """The limits a plan is held to, per joint (D,): lower ≤ q ≤ upper, |q̇| ≤ velocity,
    |q̈| ≤ acceleration; ±inf where a joint has no such limit."""

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray

    def tiled(self, c: int) -> Bounds:
        """The bounds of c copies of the joints (bases stacked along the joints)."""
        return Bounds(*(np.tile(a, c) for a in self.arrays))

    def of(self, keep: np.ndarray) -> Bounds:
        """The bounds of the joints `keep` (a mask or indices)."""
        return Bounds(*(a[keep] for a in self.arrays))

    @property
    def arrays(self) -> tuple[np.ndarray, ...]:
        return self.lower, self.upper, self.velocity, self.acceleration

    def inverse(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Per signal, (centre, 1 / half-width) per joint, both 0 where it has no limit: the
        used share of a limit is |x − centre| / half-width (a ratio > 1 exceeds it)."""
        finite = np.isfinite(self.lower) & np.isfinite(self.upper) & (self.upper > self.lower)
        lower, upper = np.where(finite, self.lower, 0.0), np.where(finite, self.upper, 1.0)
        mid, half = 0.5 * (lower + upper), 0.5 * (upper - lower)
        out = {"q": (mid, np.where(finite, 1.0 / half, 0.0))}
        for name, lim in (("qd", self.velocity), ("qdd", self.acceleration)):
            given = np.isfinite(lim) & (lim > 0)
            out[name] = (np.zeros_like(lim), np.where(given, 1.0 / np.where(given, lim, 1.0), 0.0))
        return out


@dataclass(frozen=True)
class Targets:
    """What a cost measures against: goal (D,), via state indices (V,) and values (V, D), and
    the limits the plan is held to (None: checked after planning only)."""

    goal: np.ndarray
    via_index: np.ndarray
    via_q: np.ndarray
    limits: Bounds | None = None


@dataclass(frozen=True)
class Problem:
    """A joint-space task as the core sees it: start, targets, forcing scale, the cost, and the
    goal system's drive α_x β_x (g_t − g) (D, N+1), None when the goal is g from t = 0."""

    x0: np.ndarray
    targets: Targets
    scale: np.ndarray  # (g − x0) with the paper's scaling, else ones
    cost: Cost | None = None  # None: eq. (31)
    drive: np.ndarray | None = None

    def __post_init__(self):
        if self.cost is None:
            from .cost import eq31  # here: cost imports the terms, which import this module

            object.__setattr__(self, "cost", eq31())

    @property
    def goal(self) -> np.ndarray:
        return self.targets.goal


@dataclass(frozen=True)
class Layout:
    """Which steps of which signal (q̈, q, q̇) are the columns of a rollout's array X (…, D, M):
    for each signal the sorted union of the steps the terms read, in that order."""

    steps: dict[str, np.ndarray]
    offsets: dict[str, int]
    size: int
    _found: dict = field(default_factory=dict, repr=False, compare=False)  # columns' cache

    @classmethod
    def of(cls, needs: list[dict[str, np.ndarray]], order=("qdd", "q", "qd")) -> Layout:
        steps, offsets, size = {}, {}, 0
        for name in order:
            parts = [np.asarray(n[name], dtype=int).ravel() for n in needs if name in n]
            if not parts:
                continue
            steps[name] = np.unique(np.concatenate(parts))
            offsets[name], size = size, size + len(steps[name])
        return cls(steps, offsets, size)

    def columns(self, name: str, steps) -> slice | np.ndarray:
        """The columns of signal `name` at `steps`: a slice where they are contiguous."""
        steps = np.asarray(steps, dtype=int).ravel()
        key = (name, steps.tobytes())
        if key not in self._found:
            self._found[key] = self._columns(name, steps)
        return self._found[key]

    def _columns(self, name: str, steps: np.ndarray) -> slice | np.ndarray:
        have = self.steps[name]
        idx = np.searchsorted(have, steps)
        if idx.size and (idx.max() >= len(have) or np.any(have[idx] != steps)):
            raise KeyError(f"signal {name} is not kept at steps {steps.tolist()}")
        idx = idx + self.offsets[name]
        if idx.size and np.array_equal(idx, np.arange(idx[0], idx[0] + idx.size)):
            return slice(int(idx[0]), int(idx[0]) + idx.size)
        return idx

    def pick(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """The columns X (…, D, M) of full rollouts (…, D, N+1)."""
        full = {"q": q, "qd": qd, "qdd": qdd}
        return np.concatenate([full[k][..., s] for k, s in self.steps.items()], axis=-1)


@dataclass
class Signals:
    """What the terms of a cost read of a batch of rollouts: either the columns X (K, D, M) of a
    `Layout` (the learner's priced rollouts) or full trajectories (…, D, N+1) (`full`), and the
    forcing as basis values φ (K, D, N) with ½ w gain² (D, N), or as f (…, D, N+1)."""

    n: int
    dt: float
    x: np.ndarray | None = None
    layout: Layout | None = None
    phi: np.ndarray | None = None
    half_gain2: np.ndarray | None = None
    basis_step: np.ndarray | None = None  # the basis term per step, summed over joints, (N,)
    basis_joint: np.ndarray | None = None  # the basis term per joint, summed over steps, (D,)
    trajectories: dict[str, np.ndarray] = field(default_factory=dict)  # q, qd, qdd, f full
    rows_sq: np.ndarray | None = None  # |G_t|², (D, N+1)
    _states: tuple | None = field(default=None, repr=False)

    def states(self, targets: Targets) -> tuple[np.ndarray, np.ndarray, int]:
        """The state residuals the via and terminal terms price, in one pass: r (K, D, S) of
        (q_m − v) for each via, then (q_N − g) and q̇_N, where the layout keeps them, Σ_d r²
        (K, S), and where the end's two columns start (V, or 0 when the vias are not kept)."""
        if self._states is None:
            n, via = self.n, np.asarray(targets.via_index)
            keep_via = (
                len(via) and "q" in self.layout.steps and np.isin(via, self.layout.steps["q"]).all()
            )
            keep_end = "qd" in self.layout.steps and n in self.layout.steps["qd"]
            cols, aim = [], []
            if keep_via:
                cols.append(self.get("q", via))
                aim.append(targets.via_q.T)
            if keep_end:
                cols += [self.get("q", [n]), self.get("qd", [n])]
                aim += [targets.goal[:, None], np.zeros((len(targets.goal), 1))]
            r = np.concatenate(cols, axis=-1) - np.concatenate(aim, axis=-1)
            self._states = (r, np.einsum("kdm,kdm->km", r, r), len(via) if keep_via else 0)
        return self._states

    def get(self, name: str, steps) -> np.ndarray:
        """Signal `name` at `steps`, (K, D, S): columns of X, or the full trajectory's."""
        if self.x is not None:
            return self.x[..., self.layout.columns(name, steps)]
        return self.trajectories[name][..., np.asarray(steps, dtype=int)]

    def full(self, name: str) -> np.ndarray:
        """The full trajectory of `name` ("q", "qd", "qdd"), (…, D, N+1)."""
        return self.trajectories[name]

    @property
    def f(self) -> np.ndarray:
        return self.trajectories["f"]


@dataclass
class Rollouts:
    """A batch of rollouts: basis values φ (K, D, N+1), trajectories, and the cost per step."""

    phi: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    f: np.ndarray
    step: np.ndarray  # (K, N) all priced terms, summed over joints
    terms: dict  # term → (K,) totals

    @property
    def total(self) -> np.ndarray:
        return self.step.sum(axis=-1)


@dataclass(frozen=True)
class Update:
    """One learner update: the answer's cost after it, rollouts so far, basis event."""

    update: int
    cost: float
    rollouts: int
    basis_changed: bool = False  # a new basis was adopted (ALTS)
    basis_event: str | None = None  # "kept" or "reverted" when basis learning ran


@dataclass(frozen=True)
class BasisTrial:
    """A basis tried by basis learning at `update`, the refit's cost, and whether it was kept."""

    update: int
    basis: Basis
    cost_before: float
    cost_after: float
    kept: bool


@dataclass
class Learned:
    """What a run returns: final policy, its rollout, and the history."""

    basis: Basis
    w: np.ndarray
    final: Rollouts  # the noiseless final policy (K = 1)
    initial: Rollouts  # the noiseless policy before any update
    history: list[Update] = field(default_factory=list)
    bases: list[BasisTrial] = field(default_factory=list)
    rollouts: int = 0
    optimum: Optimum | None = None  # J* of `basis`, when the run solved it (core/exact.py)
    best_update: int | None = None  # the update after which the answer was found (`best`)
