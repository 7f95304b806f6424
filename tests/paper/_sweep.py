"""The small sweep the paper-wing tests share, and how they compare its tables."""

from pathlib import Path

from alts_pin.paper.grid import Grid, make_grid, parse_times
from alts_pin.planner import METHODS

ROOT = Path(__file__).resolve().parents[2]

# A small grid: 2 via times × 4 seeds × every method (6: 48 runs) of 40 updates (~3 s in one
# process; the exact methods take milliseconds).
VIA = "1.3,1.7"
SEEDS = 4
UPDATES = 40
RUNS = 2 * SEEDS * len(METHODS)
CLI_ARGS = [
    "reproduce", "--robot", "scara", "--via-times", VIA, "--seeds", str(SEEDS),
    "--updates", str(UPDATES), "--quiet", "--no-figures",
]  # fmt: skip


def small_grid() -> Grid:
    return make_grid("scara", via_times=parse_times(VIA), seeds=SEEDS, options={"updates": UPDATES})


def tables(out: Path) -> tuple[bytes, bytes]:
    return (out / "table.md").read_bytes(), (out / "table.csv").read_bytes()


def quiet(*args) -> None:
    """A `log` that prints nothing."""
