"""The public API is typed: `mypy --strict` passes a user's script of the README's API, and
the types it sees are real (mistakes are reported), not `Any` from the lazy loading."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import alts_pin

pytest.importorskip("mypy")

ROOT = Path(__file__).resolve().parents[1]

SCRIPT = """
import numpy as np

import alts_pin as ap

robot: ap.Robot = ap.load_robot("scara")
task: ap.Task = ap.paper_task(robot, via=(1.5,))
res: ap.Result = ap.plan(task, method="ilwr-exact", seed=0)
total: float = res.cost.total
terms: dict[str, float] = res.cost.terms
via_rad: float = res.errors.vias[0].joint_rad
q, qd, qdd = res.sample(1.25)
peak: float = float(np.abs(qd).max())
res.to_json("scara.json")
res.to_csv("scara.csv")
res.to_trajectory("scara.yaml")
again: ap.Result = ap.Result.from_json("scara.json")
print(total, terms, via_rad, peak, again.ok, repr(task))
"""

# The package is analysed, its own errors not reported: as mypy treats an installed package.
CONFIG = "[mypy]\nstrict = True\n[mypy-alts_pin.*]\nfollow_imports = silent\n"


def _mypy(tmp_path: Path, text: str) -> subprocess.CompletedProcess:
    (tmp_path / "user.py").write_text(text)
    (tmp_path / "mypy.ini").write_text(CONFIG)
    return subprocess.run(
        [sys.executable, "-m", "mypy", "--config-file", "mypy.ini", "--no-incremental", "user.py"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=600,
        env={"MYPYPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
    )


# Two mistakes a type checker must see: had the lazy loading left `Any`, neither would show.
MISTAKES = """
wrong: str = res.cost.total
ap.plan(task, method=3)
"""


def test_mypy_strict_accepts_the_readme_api_and_sees_real_types(tmp_path):
    done = _mypy(tmp_path, SCRIPT + MISTAKES)
    n = len(SCRIPT.splitlines())
    errors = [line for line in done.stdout.splitlines() if ": error:" in line]
    assert len(errors) == 2, done.stdout + done.stderr  # the script itself is clean
    assert errors[0].startswith(f"user.py:{n + 2}: error: Incompatible types in assignment")
    assert errors[1].startswith(f'user.py:{n + 3}: error: Argument "method" to "plan"')


def test_the_public_names_are_listed_once_for_type_checkers():
    lazy = set(alts_pin._LAZY)
    errors = {n for n in alts_pin.__all__ if n.endswith("Error")}
    assert set(alts_pin.__all__) == lazy | errors | {"__version__"}
    assert len(alts_pin.__all__) == len(set(alts_pin.__all__))
    assert (ROOT / "alts_pin" / "py.typed").is_file()
