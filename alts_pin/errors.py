"""Exceptions a user can cause; each message says what to do. The CLI prints them on one line."""


class AltsPinError(Exception):
    """Base class of every error caused by user input."""


class RobotError(AltsPinError):
    """Unknown robot name, missing or malformed URDF, unknown frame."""


class IKError(AltsPinError):
    """Inverse kinematics found no configuration within tolerance and limits."""


class TaskError(AltsPinError):
    """A task that cannot be built: wrong sizes, non-finite values, bad times."""


class ConfigError(AltsPinError):
    """An unknown, misspelled or out-of-range planner option."""


class ResultError(AltsPinError):
    """A result file that is not one, or is damaged: names the file and the field."""


class PlanError(AltsPinError):
    """A plan that failed: learning diverged; the message says which option to change."""


class LimitsError(PlanError):
    """No plan within the robot's limits exists for the task's times: the message names the
    smallest time scale (`--time-scale`) and, with vias, the earliest first via time that work.
    `scale` holds that time scale (None where none up to the search's end works)."""

    def __init__(self, message: str, scale: float | None = None):
        super().__init__(message)
        self.scale = scale


class ExportError(AltsPinError):
    """An export that cannot be made: a thinning or stamp out of range, non-finite values."""


class OutputError(AltsPinError, OSError):
    """An output file that cannot be written (full disk, no folder, no permission, a file size
    limit): an OSError too, with `errno`, `strerror` and the file the caller named."""

    def __str__(self) -> str:
        return f"cannot write {self.filename}: {self.strerror}"
