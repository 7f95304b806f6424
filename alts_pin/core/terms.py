"""The terms a cost is made of: what each reads of a rollout, its value per step and per joint,
and, where it is quadratic, its least-squares residuals.

A term reads *signals* of the rollouts — q, q̇, q̈ at some steps, the jerk, the forcing — through
`Signals`, and says:
- `separable`: its value is a sum of per-joint values (the per-joint credit of the learner and the
  per-joint exact solve rely on it);
- `quadratic`: it is a sum of squares of affine functions of the trajectory (hence of the
  weights), given by `residuals` — the exact solver's rows and the bound's;
- `constraint`: its residuals are held at 0 (the policy space is restricted to the weights that
  meet them, `core/constraints.py`); a constraint is never priced.

A state cost (via, terminal) is charged to the step whose control produced that state (state
j+1 → step j), so PI²'s cost-to-go from step i sums exactly what the controls from i on can still
change (eq. 15). Eq. (31) is `cost.eq31`: acceleration + forcing + via + terminal + basis.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .problem import Signals, Targets

#: The signals a term may read, in the order of `Response`'s columns (q̈, q, q̇); "jerk" and "f"
#: are read through q̈ and the forcing φ.
SIGNALS = ("qdd", "q", "qd")


@dataclass(frozen=True)
class Residual:
    """scale · (signal[steps] − target): rows of a least-squares term (target (S, D) or None)."""

    signal: str  # "q", "qd", "qdd", "jerk" or "f"
    steps: np.ndarray
    scale: float
    target: np.ndarray | None = None


@dataclass(frozen=True)
class Term:
    """A term of a cost: its option name (`weight.NAME`), weight, and what it is."""

    weight: float
    exact: bool = False  # held as a constraint instead of priced

    name = ""
    separable = True
    quadratic = True
    bound = False  # a limit: the exact solve holds it as inequalities (`core/limited.py`)

    @property
    def constraint(self) -> bool:
        return self.exact

    def needs(self, n: int, targets: Targets) -> dict[str, np.ndarray]:
        """The steps of each signal it reads (of `SIGNALS`; none for φ-only terms)."""
        return {}

    def step_costs(self, sig: Signals, n: int, targets: Targets) -> np.ndarray:
        """Its value per joint and control step, (…, D, N), of full rollouts."""
        raise NotImplementedError

    def steps(self, sig: Signals, targets: Targets) -> np.ndarray:
        """Its value per control step, summed over joints, (K, N), of the priced rollouts."""
        raise NotImplementedError

    def joints(self, sig: Signals, targets: Targets) -> np.ndarray:
        """Its value per joint, summed over steps, (K, D), of the priced rollouts."""
        raise NotImplementedError

    def residuals(self, n: int, targets: Targets) -> list[Residual]:
        """Its least-squares rows (quadratic terms); a constraint's rows are unweighted."""
        raise NotImplementedError


@dataclass(frozen=True)
class AtSteps(Term):
    """A term that couples the joints, read on the configurations at steps `at` (S,), each
    step's value charged to the step before it; a kind gives its value per step (`_per_via`)."""

    at: np.ndarray = field(default_factory=lambda: np.zeros(0, int))

    separable = False
    quadratic = False

    def _per_via(self, q: np.ndarray) -> np.ndarray:
        """Its value at each of the steps, (…, S), of planned-joint values q (…, D, S)."""
        raise NotImplementedError

    def needs(self, n, targets):
        return {"q": np.asarray(self.at)}

    def step_costs(self, sig, n, targets):
        q = sig.full("q")[..., np.asarray(self.at)]
        out = np.zeros((*q.shape[:-2], 1, n))  # one row: a coupled term has no joint of its own
        out[..., 0, np.asarray(self.at) - 1] = self._per_via(q)
        return out

    def steps(self, sig, targets):
        per = self._per_via(sig.get("q", self.at))
        out = np.zeros((per.shape[0], sig.n))
        out[:, np.asarray(self.at) - 1] = per
        return out

    def joints(self, sig, targets):
        raise TypeError(f"{self.name} couples the joints: it has no per-joint value")

    def residuals(self, n, targets):
        return []


class Acceleration(Term):
    """½ w Σ_{i<N} q̈_i² (eq. 31: w = 1e3)."""

    name = "acceleration"

    def needs(self, n, targets):
        return {"qdd": np.arange(n)}

    def step_costs(self, sig, n, targets):
        return 0.5 * self.weight * sig.full("qdd")[..., :n] ** 2

    def steps(self, sig, targets):
        qdd = sig.get("qdd", np.arange(sig.n))
        return (0.5 * self.weight) * np.einsum("kdt,kdt->kt", qdd, qdd)

    def joints(self, sig, targets):
        qdd = sig.get("qdd", np.arange(sig.n))
        return (0.5 * self.weight) * np.einsum("kdt,kdt->kd", qdd, qdd)

    def residuals(self, n, targets):
        return [Residual("qdd", np.arange(n), float(np.sqrt(0.5 * self.weight)))]


class Jerk(Term):
    """½ w Σ_{i<N} q⃛_i², q⃛_i = (q̈_i − q̈_{i−1}) / dt from rest (q̈_{−1} = 0): not in eq. (31)."""

    name = "jerk"

    def needs(self, n, targets):
        return {"qdd": np.arange(n)}

    def _jerk(self, qdd: np.ndarray) -> np.ndarray:
        j = np.empty_like(qdd)
        j[..., 0] = qdd[..., 0]
        np.subtract(qdd[..., 1:], qdd[..., :-1], out=j[..., 1:])
        return j

    def step_costs(self, sig, n, targets):
        j = self._jerk(sig.full("qdd")[..., :n]) / sig.dt
        return 0.5 * self.weight * j**2

    def steps(self, sig, targets):
        j = self._jerk(sig.get("qdd", np.arange(sig.n)))
        return (0.5 * self.weight / sig.dt**2) * np.einsum("kdt,kdt->kt", j, j)

    def joints(self, sig, targets):
        j = self._jerk(sig.get("qdd", np.arange(sig.n)))
        return (0.5 * self.weight / sig.dt**2) * np.einsum("kdt,kdt->kd", j, j)

    def residuals(self, n, targets):
        return [Residual("jerk", np.arange(n), float(np.sqrt(0.5 * self.weight)))]


class Forcing(Term):
    """½ w Σ_{i<N} f_i², f the forcing as it enters the transformation system (eq. 31's a_f)."""

    name = "forcing"

    def step_costs(self, sig, n, targets):
        return 0.5 * self.weight * sig.f[..., :n] ** 2

    def steps(self, sig, targets):
        return np.einsum("kdt,kdt,dt->kt", sig.phi, sig.phi, sig.half_gain2)  # ½ f², one pass

    def joints(self, sig, targets):
        return np.einsum("kdt,kdt,dt->kd", sig.phi, sig.phi, sig.half_gain2)

    def residuals(self, n, targets):
        return [Residual("f", np.arange(n), float(np.sqrt(0.5 * self.weight)))]


class Via(Term):
    """w Σ_vias (q_m − v)², m = round(t_v / dt), charged to step m − 1 (eq. 31: w = 1e10); exact:
    the policy passes every via."""

    name = "via"

    def needs(self, n, targets):
        return {"q": np.asarray(targets.via_index)}

    def step_costs(self, sig, n, targets):
        q = sig.full("q")
        out = np.zeros_like(q[..., :n])
        for m, v in zip(targets.via_index, targets.via_q, strict=True):
            out[..., m - 1] += self.weight * (q[..., m] - v) ** 2
        return out

    def steps(self, sig, targets):
        _, per, _ = sig.states(targets)
        out = np.zeros((per.shape[0], sig.n))
        for j, m in enumerate(targets.via_index):  # one via per state: no `+=` lost to duplicates
            out[:, m - 1] += self.weight * per[:, j]
        return out

    def joints(self, sig, targets):
        r, _, _ = sig.states(targets)
        r2 = r * r
        return self.weight * r2[:, :, : len(targets.via_index)].sum(axis=-1)

    def residuals(self, n, targets):
        scale = 1.0 if self.exact else float(np.sqrt(self.weight))
        return [Residual("q", np.asarray(targets.via_index), scale, targets.via_q)]


class Terminal(Term):
    """w (q̇_N² + (q_N − g)²), charged to step N − 1 (eq. 31: w = 1e3); exact: the plan ends at
    rest at the goal (q_N = g, q̇_N = 0)."""

    name = "terminal"

    def needs(self, n, targets):
        return {"q": np.array([n]), "qd": np.array([n])}

    def step_costs(self, sig, n, targets):
        q, qd = sig.full("q"), sig.full("qd")
        out = np.zeros_like(q[..., :n])
        out[..., n - 1] = self.weight * (qd[..., n] ** 2 + (q[..., n] - targets.goal) ** 2)
        return out

    def steps(self, sig, targets):
        _, per, e = sig.states(targets)
        out = np.zeros((per.shape[0], sig.n))
        out[:, sig.n - 1] = self.weight * (per[:, e] + per[:, e + 1])
        return out

    def joints(self, sig, targets):
        r, _, e = sig.states(targets)
        r2 = r * r
        return self.weight * (r2[:, :, e] + r2[:, :, e + 1])

    def residuals(self, n, targets):
        scale = 1.0 if self.exact else float(np.sqrt(self.weight))
        steps = np.array([n])
        return [Residual("qd", steps, scale), Residual("q", steps, scale, targets.goal[None])]


class BasisTerm(Term):
    """w Σ_{i<N} |G_i|²: eq. (31)'s basis term (w = 0.1), a constant of the basis."""

    name = "basis"
    quadratic = False  # it does not depend on the weights: no residual, priced per basis

    def step_costs(self, sig, n, targets):
        return np.broadcast_to(self.weight * sig.rows_sq[:, :n], sig.full("q")[..., :n].shape)

    def steps(self, sig, targets):
        return sig.basis_step

    def joints(self, sig, targets):
        return sig.basis_joint

    def residuals(self, n, targets):
        return []


#: The share of each limit at which the learners' limit term starts (`LimitTerm.onset`): a
#: penalty leaves a small violation (≈ the other terms' pull / w), which this margin keeps inside
#: the limit (UR5, via at 0.45 s: 1.01× the velocity limit from 1.0, within it from 0.98).
LEARNER_ONSET = 0.98


@dataclass(frozen=True)
class LimitTerm(Term):
    """w Σ max(0, r − onset)² over every state of each limit's used share r (`Bounds.inverse`:
    position, |q̇|, |q̈|), charged as a state cost (q_{j+1}, q̇_{j+1}, q̈_j → step j; q̈_N to step
    N − 1): exactly 0 while a rollout is within `onset` of its limits. A hinge, not quadratic:
    the learners price it (onset LEARNER_ONSET), the exact methods hold the limits as inequality
    constraints (`core/limited.py`; onset 1: the term is 0 at their plans)."""

    onset: float = 1.0

    name = "limits"
    quadratic = False
    bound = True

    def needs(self, n, targets):
        if targets.limits is None:
            return {}
        return {s: _limit_steps(s, n) for s, (_, k) in targets.limits.inverse().items() if k.any()}

    def _per_step(self, get, n: int, targets, shape) -> np.ndarray:
        """Its value per joint and step (…, D, N); `get(signal, steps)` reads the rollouts."""
        out = np.zeros(shape)
        if targets.limits is None:
            return out
        for s, (mid, k) in targets.limits.inverse().items():
            if not k.any():
                continue
            x = get(s, _limit_steps(s, n))
            e = np.maximum(np.abs(x - mid[:, None]) * k[:, None] - self.onset, 0.0)
            e *= e
            if s == "qdd":  # q̈_0 … q̈_N: the last to the last step
                out += e[..., :n]
                out[..., n - 1] += e[..., n]
            else:
                out += e
        return self.weight * out

    def step_costs(self, sig, n, targets):
        q = sig.full("q")
        return self._per_step(lambda s, st: sig.full(s)[..., st], n, targets, q[..., :n].shape)

    def steps(self, sig, targets):
        k, d = sig.x.shape[:2]
        return self._per_step(sig.get, sig.n, targets, (k, d, sig.n)).sum(axis=1)

    def joints(self, sig, targets):
        k, d = sig.x.shape[:2]
        return self._per_step(sig.get, sig.n, targets, (k, d, sig.n)).sum(axis=-1)

    def residuals(self, n, targets):
        return []


def _limit_steps(signal: str, n: int) -> np.ndarray:
    """The states a limit is priced at: q and q̇ from state 1 (state 0 is the start, at rest,
    which no weight moves), q̈ at every state."""
    return np.arange(n + 1) if signal == "qdd" else np.arange(1, n + 1)


#: Every term with a weight option, by name (`--set weight.NAME=…`): where a new term is added.
TERMS: dict[str, type[Term]] = {
    t.name: t for t in (Acceleration, Jerk, Forcing, Via, Terminal, BasisTerm, LimitTerm)
}
