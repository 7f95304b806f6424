"""Tables: only the grid's runs count, and methods are named by their `Method.label`."""

import shutil

from _sweep import UPDATES, quiet

from alts_pin.paper.grid import make_grid
from alts_pin.paper.reproduce import reproduce
from alts_pin.paper.runs import RUNS_FILE
from alts_pin.planner import METHODS


def test_runs_outside_the_grid_are_ignored(reference_dir, tmp_path):
    shutil.copy(reference_dir / RUNS_FILE, tmp_path / RUNS_FILE)
    small = make_grid("scara", via_times=(1.3,), seeds=2, options={"updates": UPDATES})
    stats, summary, _ = reproduce(small, tmp_path, jobs=1, quiet=True, figures=False, log=quiet)
    assert stats.computed == 0 and summary.missing == 0
    assert summary.mean["alts"].n == 2


def test_methods_are_named_by_their_label(reference_dir):
    text = (reference_dir / "table.md").read_text()
    header = next(line for line in text.splitlines() if line.startswith("| via time"))
    assert header == "| via time [s] | " + " | ".join(m.label for m in METHODS.values()) + " |"
    assert "Mean row relative to ALTS: LWR-PI² " in text  # the basis learner is the unit
