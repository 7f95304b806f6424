"""The arguments of the public API, checked where they come in: a wrong type or shape is our own
error naming the argument, before anything deep in numpy or the standard library sees it.

`plan`, `make_task`, `paper_task` and the viewer's entry points call one checker each at their
top (`plan_arguments`, `task_arguments`, `paper_task_arguments`, `view_arguments`); `load_robot`
and `Result` use the small ones (`path`, `paths`, `text`). No string is taken for a list (a
`package_dirs='abc'` would be three folders), no integer for a file (it would be read as an
open file descriptor). The memory a plan will take is estimated and bounded here too.
"""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Mapping, Sequence
from dataclasses import fields

import numpy as np

from .core.config import Config
from .errors import AltsPinError, ConfigError, RobotError, TaskError

__all__ = [
    "PLAN_MEMORY",
    "hide_arguments",
    "is_text",
    "paper_task_arguments",
    "path",
    "paths",
    "plan_arguments",
    "plan_bytes",
    "task_arguments",
    "text",
    "time_argument",
    "view_arguments",
]

#: The most memory a plan may take (`plan_bytes`): the machine's share for one plan.
PLAN_MEMORY = 4 * 2**30

Error = type[AltsPinError]


def _type_name(value: object) -> str:
    return "None" if value is None else type(value).__name__


def path(value: object, name: str, error: Error) -> str:
    """A file name: a str or an os.PathLike, not empty, without NUL; as a str."""
    if isinstance(value, bool) or not isinstance(value, str | os.PathLike):
        raise error(f"{name} must be a file name (str or pathlib.Path), got {_type_name(value)}")
    text_ = os.fspath(value)
    if not isinstance(text_, str) or not text_ or "\0" in text_:
        raise error(f"{name} must be a file name, got {text_!r}")
    return text_


def paths(value: object, name: str, error: Error) -> tuple[str, ...]:
    """None or a list of file names (a single str or Path is refused: give a list)."""
    if value is None:
        return ()
    if isinstance(value, str | bytes | os.PathLike):
        raise error(
            f"{name} must be a list of folders, got one {_type_name(value)}: give [{value!r}]"
        )
    if not isinstance(value, Sequence | set | frozenset):
        raise error(f"{name} must be a list of folders, got {_type_name(value)}")
    return tuple(path(v, f"{name}[{k}]", error) for k, v in enumerate(value))


def is_text(value: str) -> bool:
    """`value` is text UTF-8 can hold (a lone surrogate, as JSON's "\\udc80" makes, is not)."""
    try:
        value.encode("utf-8")
    except UnicodeEncodeError:
        return False
    return True


def text(value: object, name: str, error: Error, optional: bool = True) -> str | None:
    """None (if `optional`) or a non-empty str."""
    if value is None and optional:
        return None
    if not isinstance(value, str) or not value:
        raise error(f"{name} must be a non-empty string, got {value!r:.60}")
    return value


def _number(value: object, name: str, error: Error, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise error(f"{name} must be a number, got {_type_name(value)} {value!r:.40}")
    x = float(value)
    if not math.isfinite(x) or (positive and x <= 0):
        raise error(f"{name} must be a {'positive ' if positive else ''}finite number, got {x}")
    return x


def _flag(value: object, name: str, error: Error, optional: bool = False) -> None:
    if (value is None and optional) or isinstance(value, bool | np.bool_):
        return
    raise error(f"{name} must be True or False{' or None' if optional else ''}, got {value!r:.40}")


def _generator(value: object, name: str, error: Error) -> None:
    if value is not None and not isinstance(value, np.random.Generator):
        raise error(
            f"{name} must be a numpy.random.Generator (numpy.random.default_rng(seed)) or None, "
            f"got {_type_name(value)}"
        )


def _point(value: object, name: str, mapping: bool = False) -> None:
    """A point of a task: numbers (a list or an array), an SE3, or (with `mapping`) a
    {joint: value} mapping."""
    if hasattr(value, "translation") and hasattr(value, "rotation"):
        return  # a pose (pinocchio.SE3)
    if mapping and isinstance(value, Mapping):
        items = list(value.values())
    elif isinstance(value, str | bytes) or not isinstance(value, Sequence | np.ndarray):
        raise TaskError(
            f"{name} must be a list of numbers (joint values, or x, y, z in m), got "
            f"{_type_name(value)} {value!r:.40}"
        )
    else:
        items = value
    try:
        np.asarray(items, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise TaskError(f"{name} must hold numbers, got {value!r:.60}") from None


def _names(value: object, name: str) -> None:
    if value is None or isinstance(value, str):
        return  # one name
    if not isinstance(value, Sequence) or not all(isinstance(v, str) for v in value):
        raise TaskError(f"{name} must be joint names (a list of str), got {value!r:.60}")


def _robot(value: object, name: str = "robot") -> None:
    from .robot import Robot  # robot.py loads Pinocchio: only when a task is checked

    if not isinstance(value, Robot | str):
        raise TaskError(
            f"{name} must be a Robot (alts_pin.load_robot(...)) or a robot name, got "
            f"{_type_name(value)}"
        )


def task_arguments(
    robot, start, goal, vias, joints, duration, dt, rng, cartesian, q_fixed, seed
) -> None:
    """`make_task`'s arguments: TaskError naming the first that is wrong."""
    _robot(robot)
    _point(start, "start")
    _point(goal, "goal")
    if isinstance(vias, str | bytes | Mapping) or not isinstance(vias, Sequence | np.ndarray):
        raise TaskError(f"vias must be a list of (time, value) pairs, got {_type_name(vias)}")
    for k, item in enumerate(vias):
        if isinstance(item, str) or not isinstance(item, Sequence) or len(item) != 2:
            raise TaskError(f"vias[{k}] must be a (time, value) pair, got {item!r:.60}")
        _number(item[0], f"vias[{k}] time", TaskError)
        _point(item[1], f"vias[{k}] point")
    _names(joints, "joints")
    _number(duration, "duration", TaskError, positive=True)
    _number(dt, "dt", TaskError, positive=True)
    _generator(rng, "rng", TaskError)
    _flag(cartesian, "cartesian", TaskError, optional=True)
    for value, what in ((q_fixed, "q_fixed"), (seed, "seed")):
        if value is not None:
            _point(value, what, mapping=True)


def paper_task_arguments(robot, via, two_via, rng, duration, dt) -> None:
    """`paper_task`'s arguments: TaskError naming the first that is wrong."""
    _robot(robot)
    if via is not None and not isinstance(via, numbers.Real):
        if isinstance(via, str | bytes | Mapping) or not isinstance(via, Sequence | np.ndarray):
            raise TaskError(f"via must be a time (s) or a list of times, got {via!r:.40}")
        for k, t in enumerate(via):
            _number(t, f"via[{k}]", TaskError)
    _flag(two_via, "two_via", TaskError)
    _generator(rng, "rng", TaskError)
    _number(duration, "duration", TaskError, positive=True)
    _number(dt, "dt", TaskError, positive=True)


def plan_arguments(
    task, method, seed, demo, acceleration_limit, via_tolerance, progress, profile, options
) -> None:
    """`plan`'s arguments: our error naming the first that is wrong; then the memory the plan
    would take (`plan_bytes`) against PLAN_MEMORY."""
    from .tasks import Task

    if not isinstance(task, Task):
        raise TaskError(
            f"task must be a Task (alts_pin.paper_task or make_task), got {_type_name(task)}"
        )
    if not isinstance(method, str):
        raise ConfigError(f"method must be a method name (a str), got {_type_name(method)}")
    if demo is not None and (
        isinstance(demo, str | bytes) or not isinstance(demo, Sequence) or len(demo) != 2
    ):
        raise TaskError(
            "demo must be a pair (t (M,), q (M, D)) of arrays, or alts_pin.demo.read_csv(path)"
        )
    limit_argument(acceleration_limit, "acceleration_limit")
    if progress is not None and not callable(progress):
        raise TaskError(f"progress must be a function (u, total) or None, got {progress!r:.40}")
    if profile is not None and not isinstance(profile, str):
        raise ConfigError(f"profile must be a profile name (a str), got {_type_name(profile)}")
    optional = {f.name for f in fields(Config) if "None" in str(f.type)}
    for key, value in options.items():
        if value is None and key not in optional:
            raise ConfigError(f"option {key} must be a value, got None")
    if seed is None:
        raise ConfigError("seed must be a whole number >= 0, got None")
    _check_memory(task, Config.from_options(profile, **options))


def limit_argument(value: object, name: str) -> None:
    """A limit argument of `plan`: None, a number or numbers — never text."""
    if value is not None and isinstance(value, str | bytes):
        raise TaskError(f"{name} must be numbers, got {value!r:.40}")


def plan_bytes(rollouts: int, joints: int, steps: int) -> int:
    """What a plan takes: ~2.4 kB per joint and step (trajectories, cost, certificate) and
    ~48 B per rollout, joint and step (measured on planar arms, 10–100 rollouts, 500–16,000
    steps, 5–40 joints), above ~100 MB of Python and the model."""
    return (2400 + 48 * rollouts) * joints * (steps + 1)


def _check_memory(task, config: Config) -> None:
    need = plan_bytes(config.rollouts, task.n_joints, task.n_steps)
    if need > PLAN_MEMORY:
        raise ConfigError(
            f"this plan would take ~{need / 2**30:.1f} GiB of memory ({config.rollouts} "
            f"rollouts × {task.n_joints} joints × {task.n_steps} steps); at most "
            f"{PLAN_MEMORY // 2**30} GiB: use fewer rollouts, joints or steps"
        )


def view_arguments(result, robot, viewer, max_fps, loop) -> None:
    """The viewer's arguments (`viz.animate` and the pages built on it)."""
    from .result import Result
    from .robot import Robot

    if not isinstance(result, Result):
        raise AltsPinError(
            f"result must be a Result (alts_pin.plan or Result.from_json), got {_type_name(result)}"
        )
    if robot is not None and not isinstance(robot, Robot):
        raise RobotError(
            f"robot must be a Robot (alts_pin.load_robot) or None, got {_type_name(robot)}"
        )
    if viewer is not None and not hasattr(viewer, "window"):
        raise AltsPinError(
            f"viewer must be a meshcat.Visualizer (viz.live_viewer().viewer) or None, got "
            f"{_type_name(viewer)}"
        )
    _number(max_fps, "max_fps", AltsPinError, positive=True)
    _flag(loop, "loop", AltsPinError)


def hide_arguments(hide: object) -> tuple[str, ...]:
    """The parts a page hides: one name or a list of names (a str is one name, not letters)."""
    if isinstance(hide, str):
        return (hide,)
    if not isinstance(hide, Sequence | set | frozenset) or not all(
        isinstance(h, str) for h in hide
    ):
        raise AltsPinError(f"hide must be a part name or a list of them, got {hide!r:.60}")
    return tuple(hide)


def time_argument(time: object) -> float | None:
    """None, or a finite number of seconds."""
    return None if time is None else _number(time, "time", AltsPinError)
