"""Demonstrations: a user's recording (arrays or a CSV with columns t, q1..qD) on the task grid."""

import os
from pathlib import Path

import numpy as np

from .errors import TaskError


def read_csv(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray]:
    """(t (M,), q (M, D)) from a CSV whose first column is time in s; a header line is allowed."""
    path = Path(path)
    if not path.is_file():
        raise TaskError(f"demonstration file {str(path)!r} not found")
    try:
        data = np.genfromtxt(path, delimiter=",", dtype=float, invalid_raise=True)
    except ValueError as exc:
        raise TaskError(f"demonstration {str(path)!r} is not a numeric CSV: {exc}") from None
    if data.ndim == 2 and np.isnan(data[0]).all():
        data = data[1:]  # header line
    if data.ndim != 2 or data.shape[1] < 2 or len(data) < 2:
        raise TaskError(f"demonstration {str(path)!r} needs columns t, q1..qD and 2+ rows")
    return data[:, 0], data[:, 1:]


def on_grid(t: np.ndarray, q: np.ndarray, grid: np.ndarray, n_joints: int) -> np.ndarray:
    """The demonstration linearly resampled onto the task grid, (D, N+1); held at its ends."""
    t, q = np.asarray(t, float), np.asarray(q, float)
    if q.ndim != 2 or q.shape[1] != n_joints or len(t) != len(q):
        raise TaskError(
            f"demonstration must have one time column and {n_joints} joint columns "
            f"(got {q.shape[1] if q.ndim == 2 else q.ndim} joint columns, {len(t)} times)"
        )
    if not (np.isfinite(t).all() and np.isfinite(q).all()):
        raise TaskError("demonstration contains NaN or inf")
    if np.any(np.diff(t) <= 0):
        raise TaskError("demonstration times must be strictly increasing")
    return np.stack([np.interp(grid, t, q[:, d]) for d in range(n_joints)])
