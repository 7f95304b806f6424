"""alts_pin: via-point trajectory learning (DMP-iLWR, PI²-DP, ALTS) on Pinocchio robot models.

The public names load on first use (PEP 562), so `import alts_pin` is cheap and a command line
that is interrupted while it starts never shows a traceback; `from alts_pin import plan` and
`alts_pin.plan` work as usual.
"""

from importlib import import_module
from typing import TYPE_CHECKING

from .errors import (
    AltsPinError,
    ConfigError,
    ExportError,
    IKError,
    LimitsError,
    OutputError,
    PlanError,
    ResultError,
    RobotError,
    TaskError,
)

if TYPE_CHECKING:  # what type checkers see; at run time `__getattr__` loads them on first use
    from .core.config import Config
    from .paper.presets import paper_task
    from .planner import METHODS, Method, plan
    from .result import (
        BasisTrial,
        Cost,
        Errors,
        HistoryEntry,
        LearnedBasis,
        Limits,
        Optimality,
        Result,
        ViaError,
        ViaPoint,
    )
    from .retime import retimed, smallest_scale, stretched
    from .robot import Robot
    from .tasks import Task, Via, make_task
    from .urdf import load_robot

# public name → the module that defines it
_LAZY = {
    "Config": ".core.config",
    "METHODS": ".planner",
    "Method": ".planner",
    "plan": ".planner",
    **dict.fromkeys(
        (
            "BasisTrial",
            "Cost",
            "Errors",
            "HistoryEntry",
            "LearnedBasis",
            "Limits",
            "Optimality",
            "Result",
            "ViaError",
            "ViaPoint",
        ),
        ".result",
    ),
    "Robot": ".robot",
    "Task": ".tasks",
    "Via": ".tasks",
    "make_task": ".tasks",
    "load_robot": ".urdf",
    "paper_task": ".paper.presets",
    **dict.fromkeys(("retimed", "smallest_scale", "stretched"), ".retime"),
}

__all__ = [  # a literal list: type checkers read the public names from it
    "METHODS",
    "AltsPinError",
    "BasisTrial",
    "Config",
    "ConfigError",
    "Cost",
    "Errors",
    "ExportError",
    "HistoryEntry",
    "IKError",
    "LearnedBasis",
    "Limits",
    "LimitsError",
    "Method",
    "Optimality",
    "OutputError",
    "PlanError",
    "Result",
    "ResultError",
    "Robot",
    "RobotError",
    "Task",
    "TaskError",
    "Via",
    "ViaError",
    "ViaPoint",
    "__version__",
    "load_robot",
    "make_task",
    "paper_task",
    "plan",
    "retimed",
    "smallest_scale",
    "stretched",
]


def __getattr__(name: str) -> object:
    if name == "__version__":  # one version source: pyproject.toml, through the metadata
        from importlib import metadata

        return metadata.version("alts-pin")
    if name not in _LAZY:
        raise AttributeError(f"module 'alts_pin' has no attribute {name!r}")
    value = getattr(import_module(_LAZY[name], __name__), name)
    globals()[name] = value  # once loaded, an ordinary attribute
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY, "__version__"})
