"""Every hyper-parameter of a plan in one frozen, validated config; keys are the CLI options."""

import difflib
import math
import numbers
from dataclasses import Field, asdict, dataclass, fields

import numpy as np

from ..errors import ConfigError

#: The cost's terms that have a weight option `weight_NAME` (`--set weight.NAME=…`).
TERM_NAMES = ("acceleration", "jerk", "forcing", "via", "terminal", "basis", "limits")


@dataclass(frozen=True)
class Config:
    """Planner options. Each default and its reason is in docs/algorithm.md, §Defaults."""

    updates: int = 500  # PI² updates; with anneal=0.01, chosen on a held-out task (docs)
    rollouts: int = 10  # K per update, as in the original PI² code
    reuse: int = 5  # best rollouts of the last update kept (the original PI² code: 5 of 10)
    basis: int = 10  # Γ kernels per joint
    noise: float = 15.0  # RMS forcing perturbation at the first update (held-out calibration)
    anneal: float = 1.0  # noise at the last update, as a fraction of the first (geometric)
    eliteness: float = 10.0  # h_e of eq. (19)
    elites: int = 5  # rollouts whose forcing feeds basis learning
    stall: float = 1e-3  # relative cost decrease below which an update counts as a stall
    patience: int = 50  # stalls in a row that trigger basis learning (the paper: 3)
    alternations: int = 10  # MaxIter: at most this many basis-learning steps
    width_floor: float = 0.5  # smallest learned width, as a fraction of the uniform width
    goal_scaling: bool = False  # forcing × (g − x0) as in the paper; False: forcing × 1
    ridge: float = 1e-8  # LfD regularisation, relative to the mean diagonal of GᵀG
    alpha_x: float = 25.0  # spring-damper gain; β_x = α_x / 4 (critical damping)
    alpha_h: float = 20.0  # sigmoid gating steepness (1/s): h falls from 0.99 to 0.01 in 0.46 s
    rho: float = 1.0  # ϱ: the phase reaches 1 (and the sigmoid gating h = 0.5) at t = ϱτ
    alpha_s: float | None = 0.25  # LWR's phase decay τ ṡ = −α_s s; None: α_x / 3 (Sec. II)
    tau: float | None = None  # phase time base τ (s); None: the task duration
    tau_x: float | None = None  # transformation time base (s); None: duration / 4
    # The learner (docs/algorithm.md §12). "pibb": per-joint episodic credit, exploration per
    # weight and constant over a rollout, Δw = Σ P (θ − w) (PI^BB, Stulp & Sigaud 2012);
    # "pi2": eqs. (15)–(20), per-step credit shared by the joints, the method's exploration.
    learner: str = "pibb"
    adapt: float = 0.05  # covariance adaptation rate (PI²-CMA); 0: the exploration keeps its shape
    cov_floor: float = 1e-6  # smallest eigenvalue of the adapted covariance, × σ₀²
    cov_cap: float = 10.0  # largest eigenvalue of the adapted covariance, × σ₀²
    best: bool = True  # the answer is the lowest-cost noiseless policy seen (else the last)
    race: int = 10  # ALTS: updates each basis runs before the better is kept; 0: the refit decides
    shape: bool = True  # the episodic learner explores ∝ the inverse of the cost's quadratic part
    step_control: bool = True  # coupled costs: the step size follows the 1/5 success rule
    spread: float = 0.1  # coupled: a sample adds this × the policy's cost on average (not noise)
    # The formulation (docs/algorithm.md §2, §13). The default plans rest to rest: the forcing
    # is gated by a ramp closed for `hold` s at each end and open after `ramp` s more, the goal
    # moves from x0 to g as a minimum-jerk goal system, the vias are met exactly and the plan ends
    # at rest at the goal exactly (constraints on the weights). The paper: eq. (2)'s sigmoid
    # gating, the goal g from t = 0, soft vias and terminal state (eq. 31's weights).
    gating: str = "ramp"  # "ramp" or "sigmoid" (eq. 2)
    hold: float = 0.02  # ramp: s the forcing stays off at each end (held-out calibration)
    ramp: float = 0.03  # ramp: s it takes to open and to close (held-out calibration)
    goal_system: str = "min-jerk"  # "min-jerk": g_t moves x0 → g over T; "step": g from t = 0
    vias: str = "exact"  # "exact": joint-space vias are constraints; "soft": weight_via
    rest: bool = True  # True: q_N = g and q̇_N = 0 are constraints; False: weight_terminal
    # The cost's terms (docs/algorithm.md §5): `--set weight.NAME=value`; 0 switches a term off.
    weight_acceleration: float = 1e3  # ½ w Σ q̈², eq. (31)'s 1e3
    weight_jerk: float = 0.0  # ½ w Σ q⃛² (q̈ from rest: q̈_{−1} = 0); not in eq. (31)
    weight_forcing: float = 0.0  # ½ w Σ f²; eq. (31): 1 (its a_f term)
    weight_via: float = 1e10  # w Σ (q_m − v)² of soft vias, eq. (31)'s 1e10
    weight_terminal: float = 1e3  # w (q̇_N² + (q_N − g)²) of a soft end, eq. (31)'s 1e3
    weight_basis: float = 0.1  # w Σ |G_t|², eq. (31)'s basis term (a constant of the basis)
    # w Σ max(0, r − 1)² of each limit's used share r at every state: the learners' limit term
    # where the plan holds the limits (docs/algorithm.md §15); 0 with limits="check"
    weight_limits: float = 1e8
    # "plan": the plan is held to the robot's limits (the exact methods: a QP; the learners: the
    # limit term); "check": the limits are checked after planning only, as the paper's protocol
    limits: str = "plan"
    # task-space vias (landmarks): per m² and per rad²; None: weight_via in units consistent
    # with a joint via's (docs/algorithm.md §14)
    weight_landmark: float | None = None
    weight_orientation: float | None = None
    # with obstacles: w Σ_steps Σ_pairs max(0, margin − d)² per m², d the signed distances of
    # the links' capsules to the obstacles and each other at a coarse set of steps (§16)
    weight_clearance: float = 1e9
    clearance_margin: float = 0.03  # m

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if v is None:
                continue
            object.__setattr__(self, f.name, _value(f, v))
        for name, choices in _CHOICES.items():
            v = getattr(self, name)
            if v not in choices:
                raise ConfigError(f"option {name} must be one of {', '.join(choices)}, got {v!r}")
        for name, (lo, hi) in _RANGES.items():
            v = getattr(self, name)
            if v is None:
                continue
            low_ok = v > lo[0] if lo[1] else v >= lo[0]
            if not (low_ok and v <= hi):
                left = "(" if lo[1] else "["
                raise ConfigError(f"option {name} must be in {left}{lo[0]:g}, {hi:g}], got {v!r}")
        if self.reuse >= self.rollouts:
            raise ConfigError(
                f"option reuse ({self.reuse}) must be smaller than rollouts ({self.rollouts})"
            )
        if self.elites > self.rollouts:
            raise ConfigError(
                f"option elites ({self.elites}) must not exceed rollouts ({self.rollouts})"
            )

    @classmethod
    def from_options(cls, profile: str | None = None, **options) -> "Config":
        """A config from keyword options over a named profile (`PROFILES`; None: the defaults);
        an unknown name is an error that suggests the closest."""
        options = {option_name(k): v for k, v in options.items()}
        for key in options:
            _field(key)
        return cls(**(profile_options(profile) | options))

    @staticmethod
    def parse(name: str, text: str) -> object:
        """The value of option `name` written as text (`--set name=text`), typed by its field.

        Raises ConfigError for an unknown name or a text that is not of the option's type; the
        range checks happen when the Config is built.
        """
        f = _field(name)
        kind, text = _kind(f), text.strip()
        if text.lower() in ("none", "default") and _optional(f):
            return None
        if kind is str:
            return text
        if kind is bool:
            if text.lower() in ("1", "true", "yes", "on"):
                return True
            if text.lower() in ("0", "false", "no", "off"):
                return False
            raise ConfigError(f"option {name}: expected true or false, got {text!r}")
        try:
            return int(text) if kind is int else float(text)
        except ValueError:
            raise ConfigError(f"option {name}: expected a number, got {text!r}") from None

    @staticmethod
    def canonical(name: str, value: object) -> object:
        """One form per setting (5 and 5.0 of a float option are one setting): for run keys."""
        if value is None or isinstance(value, bool | str) or _kind(_field(name)) is not float:
            return value
        return float(value)

    def to_dict(self) -> dict:
        return asdict(self)


#: The paper's formulation and cost: eq. (2)'s gating and phase, the goal from t = 0, the
#: (g − x0) scaling, and eq. (31) with its soft vias and terminal state.
EQ31 = {
    "alpha_s": None,
    "step_control": False,
    "shape": False,
    "gating": "sigmoid",
    "hold": 0.0,
    "ramp": 0.0,
    "goal_system": "step",
    "goal_scaling": True,
    "rho": 0.75,
    "vias": "soft",
    "rest": False,
    "weight_forcing": 1.0,
    "limits": "check",
}

#: Named sets of options. "eq31": the learners of the default profile on the paper's formulation
#: and cost, eq. (31) — bit for bit the default plans before the smooth formulation existed.
#: "paper": the protocol of the paper as this project first built it (eqs. 15–20 with the
#: method's exploration, fixed covariance annealed geometrically to 1 %, the last policy as the
#: answer, a basis kept when its refit is not worse) on eq. (31): bit for bit the plans of that
#: protocol (tests/test_unchanged.py).
PROFILES: dict[str, dict[str, object]] = {
    "default": {},
    "eq31": dict(EQ31),
    "paper": {
        **EQ31,
        "learner": "pi2",
        "adapt": 0.0,
        "noise": 10.0,
        "anneal": 0.01,
        "patience": 3,
        "best": False,
        "race": 0,
    },
}

#: The value each option added after the paper protocol takes there: a run key leaves such an
#: option out at this value, so runs.jsonl records of that protocol keep their keys.
LEGACY = {
    "learner": "pi2",
    "adapt": 0.0,
    "cov_floor": 1e-6,
    "cov_cap": 10.0,
    "best": False,
    "race": 0,
    # issue 14's formulation and cost (goal_scaling and rho existed before: they stay in keys)
    **{k: v for k, v in EQ31.items() if k not in ("goal_scaling", "rho")},
    "weight_acceleration": 1e3,
    "weight_jerk": 0.0,
    "weight_via": 1e10,
    "weight_terminal": 1e3,
    "weight_basis": 0.1,
    "weight_landmark": None,
    "weight_orientation": None,
    "weight_clearance": 1e9,
    "clearance_margin": 0.03,
    "spread": 0.1,
    "weight_limits": 1e8,  # (limits="check" there: the weight prices nothing)
}

_CHOICES = {
    "learner": ("pibb", "pi2"),
    "gating": ("ramp", "sigmoid"),
    "goal_system": ("min-jerk", "step"),
    "vias": ("exact", "soft"),
    "limits": ("plan", "check"),
}


def profile_options(profile: str | None) -> dict[str, object]:
    """The options of a named profile; an unknown name is an error that lists the known."""
    if profile is None:
        return {}
    if profile not in PROFILES:
        raise ConfigError(f"unknown profile {profile!r}; known: {', '.join(PROFILES)}")
    return dict(PROFILES[profile])


# The range of every numeric option: ((low, low excluded), high). The lows are what the method
# needs (a positive gain, ϱ ∈ [0.4762, 1] of Sec. II); the highs bound the work and memory asked
# for (K rollouts × D joints × N steps are held at once) and refuse values whose arithmetic
# overflows, with the option's name, instead of NaN joints later. docs/algorithm.md §Defaults.
_RANGES: dict[str, tuple[tuple[float, bool], float]] = {
    "updates": ((1, False), 100_000),
    "rollouts": ((1, False), 1000),
    "reuse": ((0, False), 999),
    "basis": ((1, False), 100),
    "noise": ((0, False), 1e6),
    "anneal": ((0, True), 1),
    "eliteness": ((0, True), 1e3),  # exp(−h_e) underflows past ~700: more means nothing
    "elites": ((1, False), 1000),
    "stall": ((0, False), 1),
    "patience": ((1, False), 100_000),
    "alternations": ((0, False), 1000),
    "width_floor": ((0, True), 10),
    "ridge": ((0, False), 1e3),
    "alpha_x": ((0, True), 1e4),
    "alpha_h": ((0, True), 1e4),
    "rho": ((0.4762, False), 1),
    "tau": ((0, True), 1e4),
    "tau_x": ((0, True), 1e4),
    "alpha_s": ((0, True), 1e4),
    "spread": ((0, True), 1e3),
    "adapt": ((0, False), 1),
    "cov_floor": ((0, True), 1),
    "cov_cap": ((1, False), 1e6),
    "race": ((0, False), 100_000),
    "hold": ((0, False), 1e3),
    "ramp": ((0, False), 1e3),
    **{
        f"weight_{t}": ((0, False), 1e16)
        for t in (*TERM_NAMES, "landmark", "orientation", "clearance")
    },
    "clearance_margin": ((0, False), 10),
}


def _value(f: Field, v: object) -> object:
    """An option's value as a plain bool, int or float (numpy scalars accepted), or an error."""
    kind = _kind(f)
    if kind is str:
        if not isinstance(v, str):
            raise ConfigError(f"option {f.name} must be text, got {v!r}")
        return v
    if kind is bool:
        if not isinstance(v, bool | np.bool_):
            raise ConfigError(f"option {f.name} must be true or false, got {v!r}")
        return bool(v)
    if isinstance(v, bool | np.bool_) or not isinstance(v, numbers.Real):
        raise ConfigError(f"option {f.name} must be a number, got {v!r}")
    if not math.isfinite(v):
        raise ConfigError(f"option {f.name} must be finite, got {v!r}")
    if kind is int:
        if int(v) != v:
            raise ConfigError(f"option {f.name} must be a whole number, got {v!r}")
        return int(v)
    return float(v) if isinstance(v, np.generic) else v


def _field(name: str) -> Field:
    """The Config field called `name` (`weight.NAME` is `weight_NAME`); an unknown name is an
    error that suggests the closest."""
    name = option_name(name)
    by_name = {f.name: f for f in fields(Config)}
    if name not in by_name:
        close = difflib.get_close_matches(name, list(by_name), n=1)
        hint = f"; did you mean {close[0]!r}?" if close else f"; known: {', '.join(by_name)}"
        raise ConfigError(f"unknown option {name!r}{hint}")
    return by_name[name]


def option_name(name: str) -> str:
    """The field of an option as the command line may write it: `weight.via` is `weight_via`."""
    return name.replace(".", "_", 1) if name.startswith("weight.") else name


def _kind(f: Field) -> type:
    """int, bool, str or float: the type of an option's value (annotations are strings or types)."""
    text = f.type if isinstance(f.type, str) else getattr(f.type, "__name__", str(f.type))
    return {"int": int, "bool": bool, "str": str}.get(text, float)


def _optional(f: Field) -> bool:
    return "None" in str(f.type)
