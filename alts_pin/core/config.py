"""Every hyper-parameter of a plan in one frozen, validated config; keys are the CLI options."""

import difflib
from dataclasses import Field, asdict, dataclass, fields

from ..errors import ConfigError


@dataclass(frozen=True)
class Config:
    """Planner options. Each default and its reason is in docs/algorithm.md, §Defaults."""

    updates: int = 500  # PI² updates; with anneal=0.01, chosen on a held-out task (docs)
    rollouts: int = 10  # K per update, as in the original PI² code
    reuse: int = 5  # best rollouts of the last update kept (the original PI² code: 5 of 10)
    basis: int = 10  # Γ kernels per joint
    noise: float = 10.0  # RMS forcing perturbation at the first update (held-out calibration)
    anneal: float = 0.01  # noise at the last update, as a fraction of the first (geometric)
    eliteness: float = 10.0  # h_e of eq. (19)
    elites: int = 5  # rollouts whose forcing feeds basis learning
    stall: float = 1e-3  # relative cost decrease below which an update counts as a stall
    patience: int = 3  # stalls in a row that trigger basis learning (Algorithm 1, line 13)
    alternations: int = 10  # MaxIter: at most this many basis-learning steps
    width_floor: float = 0.5  # smallest learned width, as a fraction of the uniform width
    goal_scaling: bool = True  # forcing × (g − x0) as in the paper; False: forcing × 1
    ridge: float = 1e-8  # LfD regularisation, relative to the mean diagonal of GᵀG
    alpha_x: float = 25.0  # spring-damper gain; β_x = α_x / 4 (critical damping)
    alpha_h: float = 20.0  # gating steepness (1/s): h falls from 0.99 to 0.01 in 0.46 s
    rho: float = 0.75  # ϱ: the phase reaches 1 and h = 0.5 at t = ϱτ
    tau: float | None = None  # phase time base τ (s); None: the task duration
    tau_x: float | None = None  # transformation time base (s); None: duration / 4

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if v is None:
                continue
            kind = _kind(f)
            if kind is bool:
                if not isinstance(v, bool):
                    raise ConfigError(f"option {f.name} must be true or false, got {v!r}")
                continue
            if isinstance(v, bool) or not isinstance(v, int | float):
                raise ConfigError(f"option {f.name} must be a number, got {v!r}")
            if kind is int and int(v) != v:
                raise ConfigError(f"option {f.name} must be a whole number, got {v!r}")
            if not v == v or v in (float("inf"), float("-inf")):
                raise ConfigError(f"option {f.name} must be finite, got {v!r}")
        positive = (
            "updates",
            "rollouts",
            "basis",
            "eliteness",
            "elites",
            "patience",
            "alpha_x",
            "alpha_h",
            "width_floor",
        )
        for name in positive:
            if getattr(self, name) <= 0:
                raise ConfigError(f"option {name} must be > 0, got {getattr(self, name)!r}")
        for name in ("noise", "stall", "ridge", "alternations", "reuse"):
            if getattr(self, name) < 0:
                raise ConfigError(f"option {name} must be >= 0, got {getattr(self, name)!r}")
        if not 0 < self.anneal <= 1:
            raise ConfigError(f"option anneal must be in (0, 1], got {self.anneal!r}")
        if not 0.4762 <= self.rho <= 1:  # Sec. II: ϱ ∈ [0.4762, 1]
            raise ConfigError(f"option rho must be in [0.4762, 1], got {self.rho!r}")
        if self.reuse >= self.rollouts:
            raise ConfigError(
                f"option reuse ({self.reuse}) must be smaller than rollouts ({self.rollouts})"
            )
        if self.elites > self.rollouts:
            raise ConfigError(
                f"option elites ({self.elites}) must not exceed rollouts ({self.rollouts})"
            )
        for name in ("tau", "tau_x"):
            v = getattr(self, name)
            if v is not None and v <= 0:
                raise ConfigError(f"option {name} must be > 0 seconds, got {v!r}")

    @classmethod
    def from_options(cls, **options) -> "Config":
        """A config from keyword options; an unknown name is an error that suggests the closest."""
        for key in options:
            _field(key)
        return cls(**options)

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
        if value is None or isinstance(value, bool) or _kind(_field(name)) is not float:
            return value
        return float(value)

    def to_dict(self) -> dict:
        return asdict(self)


def _field(name: str) -> Field:
    """The Config field called `name`; an unknown name is an error that suggests the closest."""
    by_name = {f.name: f for f in fields(Config)}
    if name not in by_name:
        close = difflib.get_close_matches(name, list(by_name), n=1)
        hint = f"; did you mean {close[0]!r}?" if close else f"; known: {', '.join(by_name)}"
        raise ConfigError(f"unknown option {name!r}{hint}")
    return by_name[name]


def _kind(f: Field) -> type:
    """int, bool or float: the type of an option's value (annotations are strings or types)."""
    text = f.type if isinstance(f.type, str) else getattr(f.type, "__name__", str(f.type))
    return int if text == "int" else bool if text == "bool" else float


def _optional(f: Field) -> bool:
    return "None" in str(f.type)
