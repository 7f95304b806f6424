"""The runs.jsonl store: one JSON line per finished run, appended durably, read back by key.

A sweep appends each finished run as one line (flush + fsync), so an interrupted sweep resumes
where it stopped; a line torn by a kill is cut off (and kept aside) before the next append.
Every other file of a sweep is written whole or not at all by `alts_pin.files`.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable
from pathlib import Path

__all__ = ["RUNS_FILE", "append", "load_runs", "repair"]

RUNS_FILE = "runs.jsonl"


# what the tables and figures read of a record; a line without them is damaged
_REQUIRED = {"key": str, "settings": dict, "cost": dict, "via_error_rad": float, "curve": dict}


def load_runs(
    path: str | os.PathLike, warn: Callable[[str], None] | None = None
) -> dict[str, dict]:
    """Records of runs.jsonl by key; the first of duplicate keys wins.

    A torn last line (a kill during a write) is not a finished run. A damaged line (not UTF-8,
    not JSON, a record without what the tables read) is skipped, and `warn` is told its line
    number: that run is computed again. The file itself is never rewritten here.
    """
    out: dict[str, dict] = {}
    path = Path(path)
    if not path.exists():
        return out
    with open(path, "rb") as fh:
        for number, raw in enumerate(fh, start=1):
            if not raw.endswith(b"\n"):
                break  # a line cut by a kill: not a finished run
            why = None
            try:
                rec = json.loads(raw.decode("utf-8"))
                why = _damage(rec)
            except UnicodeDecodeError:
                why = "not UTF-8 text"
            except json.JSONDecodeError as exc:
                why = f"not JSON ({exc.msg})"
            if why is not None:
                if warn is not None:
                    warn(f"{path}: line {number} skipped ({why}); that run is computed again")
                continue
            out.setdefault(rec["key"], rec)
    return out


#: Certificate fields that a record may leave None (not measured for that plan).
_OPTIONAL_CERTIFICATE = ("acceleration", "smooth_bound", "smoothness", "gradient_norm")


def _damage(rec: object) -> str | None:
    """What is wrong with a record, or None."""
    if not isinstance(rec, dict):
        return "not a JSON object"
    for name, kind in _REQUIRED.items():
        value = rec.get(name)
        ok = (
            isinstance(value, int | float) and not isinstance(value, bool)
            if kind is float
            else (isinstance(value, kind))
        )
        if not ok:
            return f"no valid {name!r}"
    if not _plausible(rec["cost"].get("total")):
        return f"no valid 'cost.total' (a number within ±{MAX_VALUE:g})"
    numbers = {
        "trajectory_cost": rec.get("trajectory_cost"),
        "via_error_rad": rec["via_error_rad"],
    }
    terms = rec["cost"].get("terms")
    if not isinstance(terms, dict):
        return "no valid 'cost.terms'"
    numbers.update({f"cost.terms.{k}": v for k, v in terms.items()})
    optimality = rec.get("optimality")
    if optimality is not None:
        if not isinstance(optimality, dict):
            return "no valid 'optimality'"
        # its numbers; `kind` is a word, and the fields added later may be None
        numbers.update(
            {
                f"optimality.{k}": v
                for k, v in optimality.items()
                if k != "kind" and not (v is None and k in _OPTIONAL_CERTIFICATE)
            }
        )
    for name, value in numbers.items():
        if not _plausible(value):
            return f"no valid {name!r} (a number within ±{MAX_VALUE:g})"
    seed = rec["settings"].get("seed")
    if isinstance(seed, bool) or not isinstance(seed, int):
        return "no valid 'settings.seed'"
    return None


#: What a number the tables read may reach (eq. (31)'s costs are ~1e6): a mean or a standard
#: deviation over 10,000 seeds of such numbers stays finite, so no table shows ±inf.
MAX_VALUE = 1e100


def _plausible(value: object) -> bool:
    return (
        isinstance(value, int | float)
        and not isinstance(value, bool)
        and math.isfinite(value)
        and abs(value) <= MAX_VALUE
    )


def repair(path: Path) -> None:
    """Cut a torn last line (a kill during a write) so that the next line starts cleanly; the
    cut bytes are kept in runs.jsonl.damaged beside it."""
    if not path.exists() or path.stat().st_size == 0:
        return
    with open(path, "rb+") as fh:
        data = fh.read()
        if data.endswith(b"\n"):
            return
        keep = data.rfind(b"\n") + 1
        with open(path.with_name(path.name + ".damaged"), "ab") as side:
            side.write(data[keep:] + b"\n")
            side.flush()
            os.fsync(side.fileno())
        fh.truncate(keep)


def append(fh, record: dict) -> None:
    """Write `record` as one line of the open runs file `fh`."""
    # One write per line, then flush and fsync: a finished run survives a kill or power cut.
    fh.write(json.dumps(record, separators=(",", ":")) + "\n")
    fh.flush()
    os.fsync(fh.fileno())
