"""The runs.jsonl store: one JSON line per finished run, appended durably, read back by key.

A sweep appends each finished run as one line (flush + fsync), so an interrupted sweep resumes
where it stopped; a line torn by a kill is cut off before the next append. Tables and figures
are written atomically (a temporary file, then a rename), never half-written.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from ..files import write_text

__all__ = ["RUNS_FILE", "append", "load_runs", "repair", "write_atomic"]

RUNS_FILE = "runs.jsonl"


def load_runs(path: str | os.PathLike) -> dict[str, dict]:
    """Records of runs.jsonl by key; the first of duplicate keys wins, a torn line is skipped."""
    out: dict[str, dict] = {}
    path = Path(path)
    if not path.exists():
        return out
    with open(path, encoding="utf-8") as fh:
        for line in fh:
            if not line.endswith("\n"):
                break  # a line cut by a kill: not a finished run
            try:
                rec = json.loads(line)
            except json.JSONDecodeError:
                continue
            if isinstance(rec, dict) and "key" in rec:
                out.setdefault(rec["key"], rec)
    return out


def repair(path: Path) -> None:
    """Cut a torn last line (a kill during a write) so that the next line starts cleanly."""
    if not path.exists() or path.stat().st_size == 0:
        return
    with open(path, "rb+") as fh:
        data = fh.read()
        if data.endswith(b"\n"):
            return
        fh.truncate(data.rfind(b"\n") + 1)


def append(fh, record: dict) -> None:
    """Write `record` as one line of the open runs file `fh`."""
    # One write per line, then flush and fsync: a finished run survives a kill or power cut.
    fh.write(json.dumps(record, separators=(",", ":")) + "\n")
    fh.flush()
    os.fsync(fh.fileno())


def write_atomic(path: Path, text: str) -> None:
    """Write a text file through a temporary file and a rename: never a half-written file."""
    write_text(path, text)
