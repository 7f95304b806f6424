"""The typed parts of a `Result`: frozen dataclasses, read by attribute."""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from ..collision_report import CollisionReport
from ..core.problem import Update
from ..limits import JointLimits


class _Part:
    """A part is read by attribute (`result.cost.total`); `to_dict()` gives its JSON layout."""

    def __getitem__(self, key: object) -> object:
        # One way to read a result: a script written against the JSON's dicts is told how.
        name = type(self).__name__
        raise TypeError(
            f"{name} is read by attribute ({name.lower()}.{key} for [{key!r}]); "
            f"{name.lower()}.to_dict() gives the JSON layout"
        )

    def to_dict(self) -> dict[str, object]:
        """The part as the JSON file holds it: plain lists, numbers and strings."""
        return {f.name: _plain(getattr(self, f.name)) for f in fields(self)}  # type: ignore[arg-type]


@dataclass(frozen=True)
class Cost(_Part):
    """Eq. (31) of the final policy: total, each term, and the demonstration's (LfD) total."""

    total: float
    terms: dict[str, float]
    initial: float


@dataclass(frozen=True)
class ViaError(_Part):
    """How far the plan passes one via point: max joint error (rad) and Cartesian (mm); for a
    via in task space, its orientation error (degrees, by FK) where a pose was given, and the
    space it is judged in (a task-space via by mm and degrees, not by its IK's joint values)."""

    t: float
    joint_rad: float
    cartesian_mm: float
    orientation_deg: float | None = None
    space: str = "joint"


@dataclass(frozen=True)
class Errors(_Part):
    """Via and goal errors in joint space (rad, max over joints) and Cartesian space (mm)."""

    vias: tuple[ViaError, ...]
    goal_rad: float
    goal_velocity: float
    goal_mm: float


@dataclass(frozen=True)
class ViaPoint(_Part):
    """A via point of the task: time (s), planned-joint values, position (m, world) or None, the
    landmark's rotation (3, 3) where a pose was given, and the space it is scored in."""

    t: float
    q: np.ndarray
    position: np.ndarray | None
    rotation: np.ndarray | None = None
    space: str = "joint"


@dataclass(frozen=True)
class HistoryEntry(Update, _Part):
    """One PI² update (the core's `Update`): cost after it, rollouts so far, basis event."""


@dataclass(frozen=True)
class LearnedBasis(_Part):
    """Kernel centres and widths on the phase axis, (D, Γ)."""

    centers: np.ndarray
    widths: np.ndarray


@dataclass(frozen=True)
class BasisTrial(_Part):
    """A basis tried by basis learning at `update`, its refit cost, and whether it was kept."""

    update: int
    centers: np.ndarray
    widths: np.ndarray
    cost_before: float
    cost_after: float
    kept: bool


@dataclass(frozen=True)
class Optimality(_Part):
    """The certificate of a plan: eq. (31)'s exact optimum on its final basis and the bound of any
    trajectory of the transformation system, both with that basis's basis term (which depends on
    neither w nor the trajectory), so that cost.total ≥ optimum ≥ bound compare like with like.
    """

    optimum: float  # J* of the final basis (its basis term included): compare with cost.total
    basis_term: float  # eq. (31)'s basis term of the final basis, in optimum and bound alike
    bound: float  # min of eq. (31) over any DMP trajectory, + basis_term
    optimizer_gap: float  # cost.total / optimum − 1: what the optimizer left on its basis
    basis_gap: float  # optimum / bound − 1: what the basis leaves to any trajectory
    via_error: float  # the optimum's max joint via error (rad)
    seconds: float  # what computing this certificate took
    # smoothness (None in files written before it): Σ_{i<N} q̈_i² of the plan (rad²/s⁴), the
    # rest-to-rest minimum through the same points on the same grid, and their ratio
    acceleration: float | None = None
    smooth_bound: float | None = None
    smoothness: float | None = None
    # "optimum": the exact minimum on the basis; "local": a local optimum by Gauss–Newton (a cost
    # that is not quadratic: task-space landmarks), its gradient norm |∇J| at the end
    kind: str = "optimum"
    gradient_norm: float | None = None


@dataclass(frozen=True)
class JointLimitsEntry(JointLimits, _Part):
    """One joint's use of its limits (`limits.JointLimits`): peaks, ranges, the worst ratio."""


@dataclass(frozen=True)
class Limits(_Part):
    """The limit check of the trajectory (`limits.check_limits`) and its verdict."""

    ok: bool
    joints: tuple[JointLimitsEntry, ...]


def percent(x: float) -> str:
    """A certificate's gap as people read it: 0.079 %, 1.6 %, 63 %."""
    return f"{100 * x:.2g} %" if abs(x) < 0.1 else f"{100 * x:.0f} %"


def _plain(value: object) -> object:
    """JSON-ready form of a part's value."""
    if isinstance(value, _Part | CollisionReport):
        return value.to_dict()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):  # a numpy scalar (np.bool_ is no JSON bool)
        return value.item()
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    return value


@dataclass(frozen=True)
class JointSpacePlan(_Part):
    """A task-space plan's twin in joint space (the landmarks' IK, the optimum on the initial
    basis): its cost, Σ q̈² and joint travel Σ_d ∫|q̇_d| dt (rad), and the plan's own two."""

    cost: float
    acceleration: float
    travel: float
    plan_acceleration: float
    plan_travel: float
