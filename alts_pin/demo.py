"""Demonstrations: a user's recording of the planned joints (a CSV or arrays) on the task grid.

CSV format (read by the `csv` module: quoted cells, `#` comment lines): one row per sample, a
time (s) and one column per planned joint (rad, or m for a prismatic joint). A header line is
optional (it may start with `#`); with one, the time is the column named `t` or `time` (else
column 0, and a note says so), and `read_csv(path, joints=...)` takes the joint columns by name
(exactly, or without outer spaces), in the order of `joints`; other columns (`<joint>.velocity`
and `.acceleration` as the `--csv` export writes them, the unnamed index of pandas' `to_csv`)
are left out. Without a header, column 0 is the time and the others follow the planned joints'
order. Times must be finite and strictly increasing; they are shifted to start at 0, and a
demonstration lasting longer or shorter than the task is time-scaled to its duration (a note
says by how much) unless exact time is asked for, which refuses it instead.
"""

from __future__ import annotations

import csv
import io
import logging
import math
import os
from collections.abc import Sequence

import numpy as np

from . import arguments
from .errors import TaskError
from .export import csv_name
from .files import read_bounded

__all__ = ["Demonstration", "fit_times", "on_grid", "read_csv"]

_log = logging.getLogger(__name__)
_DERIVATIVES = (".velocity", ".acceleration")
_DURATION_TOL = 1e-6  # relative: a duration this close to the task's is the task's
_TIME_NAMES = ("t", "time")
#: The largest demonstration file read (20,000 steps × 50 joints in full precision is ~25 MB).
MAX_DEMO_BYTES = 64 * 2**20
#: A joint value (rad or m) and a time (s) beyond these are no recording of a robot's motion:
#: refused with their line (1e308 would overflow the derivatives, and be blamed on the noise).
MAX_VALUE = 1e6
MAX_TIME = 1e11  # s: Unix times (~1.8e9) are fine
_too_large = (
    f"a joint value beyond ±{MAX_VALUE:g} (rad or m) or a time beyond ±{MAX_TIME:g} s is no "
    "recording of a robot's motion"
)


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
    name = arguments.path(path, "path", TaskError)
    if joints is not None and (
        isinstance(joints, str)
        or not isinstance(joints, Sequence)
        or not all(isinstance(j, str) for j in joints)
    ):
        raise TaskError(f"joints must be a list of joint names, got {joints!r:.60}")
    if duration is not None and (
        isinstance(duration, bool) or not isinstance(duration, int | float)
    ):
        raise TaskError(f"duration must be a number of seconds or None, got {duration!r:.40}")
    where = f"demonstration {name!r}"
    data = read_bounded(path, MAX_DEMO_BYTES, "demonstration file", TaskError)
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise TaskError(f"cannot read {where}: not UTF-8 text ({exc.reason})") from None
    header, rows, lines = _parse(text, where)
    if len(rows) < 2 or len(rows[0]) < 2:
        raise TaskError(f"{where} needs columns t, q1..qD and 2+ rows")
    table = np.array(rows, dtype=float)
    time_col, notes = _time_column(header)
    q, columns = _columns(table, header, time_col, joints, where)
    _check_values(table[:, time_col], q, lines, where)
    t, note = fit_times(table[:, time_col], duration, exact_time=exact_time)
    return Demonstration(t, q, columns, "; ".join(filter(None, [*notes, note])))


def _parse(text: str, where: str) -> tuple[list[str] | None, list[list[float]], list[int]]:
    """(header names or None, rows of numbers, the line number of each row), read by the csv
    module: quoted cells, a `#` before the header, comment lines, blank lines."""
    header: list[str] | None = None
    rows: list[list[float]] = []
    lines: list[int] = []
    reader = csv.reader(io.StringIO(text, newline=""), skipinitialspace=True)
    try:
        for cells in reader:
            number = reader.line_num
            if not any(c.strip() for c in cells):
                continue
            commented = cells[0].lstrip().startswith("#")
            if commented:
                cells = [cells[0].lstrip()[1:].lstrip(), *cells[1:]]
            values = _numbers(cells)
            if values is None and not rows and header is None:
                header = [csv_name(c) for c in cells]  # before any data: the column names
                continue
            if commented:
                continue
            if values is None:
                raise TaskError(f"{where}, line {number}: expected numbers, got {_shown(cells)}")
            if rows and len(values) != len(rows[0]):
                raise TaskError(
                    f"{where}, line {number}: {len(values)} values, but the first row has "
                    f"{len(rows[0])}"
                )
            rows.append(values)
            lines.append(number)
    except csv.Error as exc:
        why = "a cell longer than any number" if "field limit" in str(exc) else f"not CSV ({exc})"
        raise TaskError(f"{where}, line {reader.line_num}: {why}") from None
    if header is not None and rows and len(header) != len(rows[0]):
        raise TaskError(
            f"{where}: the header names {len(header)} columns, the rows have {len(rows[0])}"
        )
    return header, rows, lines


def _shown(cells: list[str]) -> str:
    """A bad line as a message shows it: at most 60 characters."""
    text = ",".join(cells)
    return repr(text if len(text) <= 60 else text[:57] + "...")


def _numbers(fields: list[str]) -> list[float] | None:
    try:
        return [float(f) for f in fields]
    except ValueError:
        return None


def _time_column(header: list[str] | None) -> tuple[int, list[str]]:
    """The column of the times: the first named t or time, else column 0 (and a note)."""
    if header is None:
        return 0, ["no header: column 0 is the time, the next ones the planned joints in order"]
    named = [k for k, n in enumerate(header) if n.strip().lower() in _TIME_NAMES]
    if named:
        return named[0], []
    return 0, [f"no column named t or time: column 0 ({header[0]!r}) is taken as the time"]


def _match(name: str, header: list[str], skip: int) -> int | None:
    """The column named `name`: exactly, else the one equal to it without outer spaces."""
    exact = [k for k, n in enumerate(header) if n == name and k != skip]
    if exact:
        return exact[0]
    loose = [k for k, n in enumerate(header) if n.strip() == name.strip() and k != skip]
    return loose[0] if len(loose) == 1 else None


def _columns(
    table: np.ndarray,
    header: list[str] | None,
    time_col: int,
    joints: Sequence[str] | None,
    where: str,
) -> tuple[np.ndarray, tuple[str, ...] | None]:
    """The joint columns (M, D) and their names: by name with a header, else in order."""
    if header is None:
        values = np.delete(table, time_col, axis=1)
        if joints is not None and values.shape[1] != len(joints):
            raise TaskError(
                f"{where} has {values.shape[1]} joint columns but the task plans {len(joints)} "
                f"({', '.join(joints)}); give one column per joint, or a header naming them"
            )
        return values, None
    if joints is None:
        keep = [
            k
            for k, n in enumerate(header)
            if k != time_col and n.strip() and not n.endswith(_DERIVATIVES)
        ]
        keep = keep or [k for k in range(len(header)) if k != time_col]
        return table[:, keep], tuple(header[k] for k in keep)
    found = {j: _match(j, header, time_col) for j in joints}
    missing = [j for j, k in found.items() if k is None]
    if missing:
        names = [n for k, n in enumerate(header) if k != time_col]
        raise TaskError(
            f"{where} has no column for joint{'s' * (len(missing) > 1)} {', '.join(missing)}: "
            f"its header names {', '.join(names)}; name a column after each planned joint"
        )
    return table[:, [found[j] for j in joints]], tuple(joints)


def _check_values(t: np.ndarray, q: np.ndarray, lines: list[int], where: str) -> None:
    """TaskError at the first non-finite or out-of-range value or non-increasing time, naming
    its line."""
    bad = np.flatnonzero(~(np.isfinite(t) & np.isfinite(q).all(axis=1)))
    if bad.size:
        raise TaskError(f"{where}, line {lines[bad[0]]}: values must be finite (no NaN or inf)")
    bad = np.flatnonzero((np.abs(t) > MAX_TIME) | (np.abs(q) > MAX_VALUE).any(axis=1))
    if bad.size:
        raise TaskError(f"{where}, line {lines[bad[0]]}: {_too_large}")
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
        if not (math.isfinite(factor) and (np.diff(t) > 0).all()):
            raise TaskError(
                f"the demonstration lasts {span:.3g} s, too short to be time-scaled to the "
                f"task's {duration:.6g} s (its times would not stay apart): give its times in s"
            )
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
    if t.ndim != 1:
        raise TaskError(f"demonstration times must be a list (M,), got shape {t.shape}")
    if q.ndim != 2 or q.shape[1] != n_joints or len(t) != len(q):
        raise TaskError(
            f"demonstration must have one time column and {n_joints} joint columns "
            f"(got {q.shape[1] if q.ndim == 2 else q.ndim} joint columns, {len(t)} times)"
        )
    if len(t) < 2:
        raise TaskError("a demonstration needs 2 or more samples")
    if not (np.isfinite(t).all() and np.isfinite(q).all()):
        raise TaskError("demonstration contains NaN or inf")
    if (np.abs(t) > MAX_TIME).any() or (np.abs(q) > MAX_VALUE).any():
        raise TaskError(f"demonstration: {_too_large}")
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
