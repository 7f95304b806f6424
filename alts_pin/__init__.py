"""alts_pin: via-point trajectory learning (DMP-iLWR, PI²-DP, ALTS) on Pinocchio robot models."""

from importlib import metadata

from .core.config import Config
from .errors import AltsPinError, ConfigError, IKError, ResultError, RobotError, TaskError
from .paper.presets import paper_task
from .planner import METHODS, Method, plan
from .result import (
    BasisTrial,
    Cost,
    Errors,
    HistoryEntry,
    LearnedBasis,
    Result,
    ViaError,
    ViaPoint,
)
from .robot import Robot
from .tasks import Task, Via, make_task
from .urdf import load_robot

__version__ = metadata.version("alts-pin")  # one version source: pyproject.toml

__all__ = [
    "METHODS",
    "AltsPinError",
    "BasisTrial",
    "Config",
    "ConfigError",
    "Cost",
    "Errors",
    "HistoryEntry",
    "IKError",
    "LearnedBasis",
    "Method",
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
]
