"""`Result`: everything a plan produced, as typed parts; its JSON file, validated and atomic.

The parts (`parts.py`) are frozen dataclasses read by attribute (`result.cost.total`; a
part's `to_dict()` is its JSON layout). JSON is made and read here only: `Result.to_dict` /
`to_json` (`record.py`) write the layout the files have always had, `Result.from_dict` /
`from_json` check every field (`reader.py`) and raise `ResultError` naming the file and the field.
"""

from .parts import (
    BasisTrial,
    Cost,
    Errors,
    HistoryEntry,
    JointLimitsEntry,
    JointSpacePlan,
    LearnedBasis,
    Limits,
    Optimality,
    ViaError,
    ViaPoint,
)
from .record import Result

__all__ = [
    "BasisTrial",
    "Cost",
    "Errors",
    "HistoryEntry",
    "JointLimitsEntry",
    "JointSpacePlan",
    "LearnedBasis",
    "Limits",
    "Optimality",
    "Result",
    "ViaError",
    "ViaPoint",
]
