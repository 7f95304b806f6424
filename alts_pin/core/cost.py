"""A cost as a sum of terms (`core/terms.py`): its value per step, per joint and per term, the
constraints among its terms, and eq. (31) as such a sum (`eq31`).

Control steps j = 0..N−1 carry the running terms; a state cost (via point, terminal) is charged
to the step whose control produced that state (state j+1 → step j), so the cost-to-go from
step i sums exactly what the controls from i on can still change (PI², eq. 15).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .problem import Signals, Targets
from .terms import TERMS, Acceleration, BasisTerm, Forcing, Residual, Term, Terminal, Via

__all__ = ["Cost", "Targets", "eq31", "of_weights", "per_step", "totals"]


@dataclass(frozen=True)
class Cost:
    """A sum of terms. The priced terms (not constraints) are reported in this order."""

    terms: tuple[Term, ...]

    def __post_init__(self):
        names = [t.name for t in self.terms]
        if len(set(names)) != len(names):
            raise ValueError(f"a cost names each term once, got {names}")

    @property
    def priced(self) -> tuple[Term, ...]:
        return tuple(t for t in self.terms if not t.constraint)

    @property
    def constraints(self) -> tuple[Term, ...]:
        return tuple(t for t in self.terms if t.constraint)

    @property
    def separable(self) -> bool:
        """Every term is a sum of per-joint values (the dynamics separate too)."""
        return all(t.separable for t in self.terms)

    @property
    def quadratic(self) -> bool:
        """Every priced term is a sum of squares of affine functions of the weights (or a
        constant of the basis, or a limit, held as inequalities: `core/limited.py`): one
        least-squares solve (a QP under limits) finds the optimum."""
        return all(t.quadratic or t.bound or isinstance(t, BasisTerm) for t in self.priced)

    def weight(self, name: str) -> float:
        """The weight of term `name`, 0 if the cost has none."""
        return next((t.weight for t in self.terms if t.name == name), 0.0)

    def needs(self, n: int, targets: Targets, constraints: bool = False) -> list[dict]:
        """The signals and steps the priced terms (or the constraints) read."""
        which = self.constraints if constraints else self.priced
        return [t.needs(n, targets) for t in which]

    def step_costs(self, sig: Signals, targets: Targets) -> dict[str, np.ndarray]:
        """Every priced term per joint and control step of full rollouts, (…, D, N) each."""
        return {t.name: t.step_costs(sig, sig.n, targets) for t in self.priced}

    def price_steps(self, sig: Signals, targets: Targets, k: int) -> np.ndarray:
        """The priced terms per control step, summed over joints, (K, N): PI²'s costs."""
        return self._summed([t.steps(sig, targets) for t in self._pricing()], (k, sig.n))

    def price_joints(self, sig: Signals, targets: Targets, k: int, d: int) -> np.ndarray:
        """The priced terms per joint, summed over steps, (K, D): the per-joint credit's costs."""
        return self._summed([t.joints(sig, targets) for t in self._pricing()], (k, d))

    @staticmethod
    def _summed(values: list[np.ndarray], shape: tuple[int, int]) -> np.ndarray:
        """The sum of the terms' arrays in order, into the first (its memory layout kept: the
        learner's later sums over its axes then add in the same order as they always did)."""
        if not values:
            return np.zeros(shape)
        out = np.array(np.broadcast_to(values[0], shape), order="K")
        for v in values[1:]:
            out += v
        return out

    def residuals(self, n: int, targets: Targets) -> list[tuple[str, Residual]]:
        """The least-squares rows of the priced quadratic terms, heaviest first (a QR of a
        stiffly weighted problem is accurate then; `core/optimum.py`)."""
        rows = [(t.name, r) for t in self.priced for r in t.residuals(n, targets)]
        return sorted(rows, key=lambda tr: -tr[1].scale)

    def constraint_rows(self, n: int, targets: Targets) -> list[Residual]:
        """The residuals the constraints hold at 0."""
        return [r for t in self.constraints for r in t.residuals(n, targets)]

    def _pricing(self) -> tuple[Term, ...]:
        """The priced terms in the order their sums are formed: the forcing first, as the first
        implementation of eq. (31) did (so that its plans stay bitwise the same)."""
        return tuple(sorted(self.priced, key=lambda t: not isinstance(t, Forcing)))


def eq31(
    acceleration: float = 1e3,
    forcing: float = 1.0,
    via: float = 1e10,
    terminal: float = 1e3,
    basis: float = 0.1,
) -> Cost:
    """Eq. (31): 0.5 Σ (1e3 ẍ² + a_f²) + 1e10 Σ_vias (x_m − v)² + 1e3 (ẋ_N² + (x_N − g)²)
    + 0.1 Σ |G|², per joint, summed."""
    return Cost(
        (
            Acceleration(acceleration),
            Forcing(forcing),
            Via(via),
            Terminal(terminal),
            BasisTerm(basis),
        )
    )


def of_weights(weights: dict[str, float], exact: set[str] = frozenset()) -> Cost:
    """The cost of the named terms' weights (`TERMS`, in its order), a weight of 0 leaving its
    term out; the terms named in `exact` are constraints."""
    terms = []
    for name, kind in TERMS.items():
        if name in exact:
            terms.append(kind(1.0, exact=True))
        elif weights.get(name, 0.0) > 0:
            terms.append(kind(float(weights[name])))
    return Cost(tuple(terms))


def totals(terms: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Each term summed over joints and steps: shape (...) per term."""
    return {k: v.sum(axis=(-2, -1)) for k, v in terms.items()}


def per_step(terms: dict[str, np.ndarray]) -> np.ndarray:
    """All terms summed over joints, per control step: (..., N) — what PI² needs."""
    return sum(v.sum(axis=-2) for v in terms.values())
