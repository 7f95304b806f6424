"""alts_pin: via-point trajectory learning (DMP-iLWR, PI²-DP, ALTS) on Pinocchio robot models."""

from .core.config import Config
from .errors import AltsPinError, ConfigError, IKError, RobotError, TaskError
from .planner import METHODS, plan
from .result import Result
from .robot import Robot, load_robot
from .tasks import Task, Via, make_task, paper_task

__version__ = "0.1.0"

__all__ = [
    "METHODS",
    "AltsPinError",
    "Config",
    "ConfigError",
    "IKError",
    "Result",
    "Robot",
    "RobotError",
    "Task",
    "TaskError",
    "Via",
    "__version__",
    "load_robot",
    "make_task",
    "paper_task",
    "plan",
]
