"""Demonstrations: a user's recording of the planned joints (a CSV or arrays) on the task grid.

CSV format: one row per sample, comma-separated; the first column is the time (s), then one
column per planned joint (rad, or m for a prismatic joint). A header line is optional (it may
start with `#`); with one, `read_csv(path, joints=...)` takes the columns by joint name, in the
order of `joints`, and columns named `<joint>.velocity` or `<joint>.acceleration` (as the
`--csv` export writes them) are left out. Without a header, the columns follow the planned
joints' order. Times must be finite and strictly increasing; they are shifted to start at 0,
and a demonstration lasting longer or shorter than the task is time-scaled to its duration (a
note says by how much) unless exact time is asked for, which refuses it instead.
"""

from __future__ import annotations

import logging
import math
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .errors import TaskError

__all__ = ["Demonstration", "fit_times", "on_grid", "read_csv"]

_log = logging.getLogger(__name__)
_DERIVATIVES = (".velocity", ".acceleration")
_DURATION_TOL = 1e-6  # relative: a duration this close to the task's is the task's


class Demonstration(tuple):
    """(t (M,), q (M, D)), unpacking as `t, q = demo`; `columns` names q's columns (None
    without a header), `note` says how the times were changed ("" if they were not)."""

    columns: tuple[str, ...] | None
    note: str

    def __new__(cls, t, q, columns: Sequence[str] | None = None, note: str = ""):
        self = super().__new__(cls, (np.asarray(t, dtype=float), np.asarray(q, dtype=float)))
        self.columns = None if columns is None else tuple(columns)
        self.note = note
        return self

    @property
    def t(self) -> np.ndarray:
        """Times (M,), s."""
        return self[0]

    @property
    def q(self) -> np.ndarray:
        """Joint values (M, D)."""
        return self[1]


def read_csv(
    path: str | os.PathLike,
    *,
    joints: Sequence[str] | None = None,
    duration: float | None = None,
    exact_time: bool = False,
) -> Demonstration:
    """The demonstration in a CSV file (format: the module's docstring), times from 0.

    `joints`: the planned joints, to match a header's columns (or check their count). With
    `duration` (the task's, s) the times are also scaled to it, or with `exact_time` a
    demonstration of another duration is refused; `Demonstration.note` says what was done.
    """
    path = Path(path)
    where = f"demonstration {str(path)!r}"
    if not path.is_file():
        raise TaskError(f"demonstration file {str(path)!r} not found")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise TaskError(f"cannot read {where}: {exc}") from None
    header, rows, lines = _parse(text, where)
    if len(rows) < 2 or len(rows[0]) < 2:
        raise TaskError(f"{where} needs columns t, q1..qD and 2+ rows")
    data = np.array(rows, dtype=float)
    q, columns = _columns(data[:, 1:], header, joints, where)
    _check_values(data[:, 0], q, lines, where)
    t, note = fit_times(data[:, 0], duration, exact_time=exact_time)
    return Demonstration(t, q, columns, note)


def _parse(text: str, where: str) -> tuple[list[str] | None, list[list[float]], list[int]]:
    """(header names or None, rows of numbers, the line number of each row)."""
    header: list[str] | None = None
    rows: list[list[float]] = []
    lines: list[int] = []
    for number, line in enumerate(text.splitlines(), 1):
        body = line.strip()
        if not body:
            continue
        commented = body.startswith("#")
        fields = [f.strip() for f in body.lstrip("#").split(",")]
        values = _numbers(fields)
        if values is None and not rows and header is None:
            header = fields  # the first line that is not numbers, before any data
            continue
        if commented:
            continue
        if values is None:
            raise TaskError(f"{where}, line {number}: expected numbers, got {body!r}")
        if rows and len(values) != len(rows[0]):
            raise TaskError(
                f"{where}, line {number}: {len(values)} values, but the first row has "
                f"{len(rows[0])}"
            )
        rows.append(values)
        lines.append(number)
    if header is not None and rows and len(header) != len(rows[0]):
        raise TaskError(
            f"{where}: the header names {len(header)} columns, the rows have {len(rows[0])}"
        )
    return header, rows, lines


def _numbers(fields: list[str]) -> list[float] | None:
    try:
        return [float(f) for f in fields]
    except ValueError:
        return None


def _columns(
    values: np.ndarray, header: list[str] | None, joints: Sequence[str] | None, where: str
) -> tuple[np.ndarray, tuple[str, ...] | None]:
    """The joint columns (M, D) and their names: by name with a header, else in order."""
    if header is None:
        if joints is not None and values.shape[1] != len(joints):
            raise TaskError(
                f"{where} has {values.shape[1]} joint columns but the task plans {len(joints)} "
                f"({', '.join(joints)}); give one column per joint, or a header naming them"
            )
        return values, None
    names = header[1:]
    if joints is None:
        keep = [k for k, n in enumerate(names) if not n.endswith(_DERIVATIVES)]
        keep = keep or list(range(len(names)))
        return values[:, keep], tuple(names[k] for k in keep)
    missing = [j for j in joints if j not in names]
    if missing:
        raise TaskError(
            f"{where} has no column for joint{'s' * (len(missing) > 1)} {', '.join(missing)}: "
            f"its header names {', '.join(names)}; name a column after each planned joint"
        )
    return values[:, [names.index(j) for j in joints]], tuple(joints)


def _check_values(t: np.ndarray, q: np.ndarray, lines: list[int], where: str) -> None:
    """TaskError at the first non-finite value or non-increasing time, naming its line."""
    bad = np.flatnonzero(~(np.isfinite(t) & np.isfinite(q).all(axis=1)))
    if bad.size:
        raise TaskError(f"{where}, line {lines[bad[0]]}: values must be finite (no NaN or inf)")
    back = np.flatnonzero(np.diff(t) <= 0)
    if back.size:
        k = int(back[0]) + 1
        raise TaskError(
            f"{where}, line {lines[k]}: times must be strictly increasing "
            f"({t[k]:g} s after {t[k - 1]:g} s)"
        )


def fit_times(
    t: object, duration: float | None, *, exact_time: bool = False
) -> tuple[np.ndarray, str]:
    """Times shifted to start at 0 and, with a `duration`, scaled to end at it; and a note.

    With `exact_time`, a demonstration lasting another duration is a TaskError instead.
    """
    t = np.asarray(t, dtype=float)
    if duration is not None and not (math.isfinite(duration) and duration > 0):
        raise TaskError(f"the task's duration must be a positive number of seconds, got {duration}")
    notes = []
    if t[0] != 0.0:
        notes.append(f"demonstration times start at {t[0]:.6g} s: shifted to start at 0")
        t = t - t[0]
    span = float(t[-1])
    if duration is not None and abs(span - duration) > _DURATION_TOL * duration:
        if exact_time:
            raise TaskError(
                f"the demonstration lasts {span:.6g} s but the task {duration:.6g} s: give one "
                "of the task's duration, or let it be time-scaled (no exact time)"
            )
        factor = duration / span
        t = t * factor
        notes.append(
            f"demonstration of {span:.6g} s time-scaled by {factor:.4g} to the task's "
            f"{duration:.6g} s"
        )
    return t, "; ".join(notes)


def on_grid(
    t: np.ndarray,
    q: np.ndarray,
    grid: np.ndarray,
    n_joints: int,
    *,
    exact_time: bool = False,
    notes: list[str] | None = None,
) -> np.ndarray:
    """The demonstration linearly resampled onto the task grid, (D, N+1); held at its ends.

    Its times are first shifted to the grid's start and scaled to its span (`fit_times`); the
    note saying so is appended to `notes`, or logged as a warning when `notes` is None.
    """
    t, q = np.asarray(t, float), np.asarray(q, float)
    if q.ndim != 2 or q.shape[1] != n_joints or len(t) != len(q):
        raise TaskError(
            f"demonstration must have one time column and {n_joints} joint columns "
            f"(got {q.shape[1] if q.ndim == 2 else q.ndim} joint columns, {len(t)} times)"
        )
    if len(t) < 2:
        raise TaskError("a demonstration needs 2 or more samples")
    if not (np.isfinite(t).all() and np.isfinite(q).all()):
        raise TaskError("demonstration contains NaN or inf")
    if np.any(np.diff(t) <= 0):
        raise TaskError("demonstration times must be strictly increasing")
    grid = np.asarray(grid, dtype=float)
    t, note = fit_times(t, float(grid[-1] - grid[0]), exact_time=exact_time)
    if grid[0] != 0.0:
        t = t + grid[0]
    if note:
        if notes is None:
            _log.warning(note)
        else:
            notes.append(note)
    return np.stack([np.interp(grid, t, q[:, d]) for d in range(n_joints)])
