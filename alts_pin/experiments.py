"""The old home of the paper's experiments, kept so that `from alts_pin import experiments` works.

Everything moved to the paper wing, alts_pin/paper/: grid, runs, sweep, tables, figures and
reproduce. New code imports from there.
"""

from .paper.figures import write_figures
from .paper.grid import PASS_TOL, Grid, Run, SweepError, make_grid, parse_times
from .paper.reproduce import reproduce
from .paper.runs import RUNS_FILE, load_runs
from .paper.sweep import SweepStats, run_one, sweep
from .paper.tables import Summary, headline, summarize, table_csv, table_markdown, write_tables

__all__ = [
    "PASS_TOL", "RUNS_FILE", "Grid", "Run", "Summary", "SweepError", "SweepStats", "headline",
    "load_runs", "make_grid", "parse_times", "reproduce", "run_one", "summarize", "sweep",
    "table_csv", "table_markdown", "write_figures", "write_tables",
]  # fmt: skip
