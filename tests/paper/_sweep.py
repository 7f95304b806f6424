"""The small sweep the paper-wing tests share, and how they compare its tables."""

from pathlib import Path

from alts_pin.paper.grid import Grid, make_grid, parse_times
from alts_pin.planner import LEARNING, METHODS

ROOT = Path(__file__).resolve().parents[2]

# A small grid: 2 via times × 4 seeds × every method (6: 48 runs) of 40 updates, for the default
# and the eq31 profiles, and the same for the paper profile's learning methods (4: 32 runs) (~8 s
# in one process; the exact methods take milliseconds).
VIA = "1.3,1.7"
SEEDS = 4
UPDATES = 40
RUNS_DEFAULT = 2 * SEEDS * len(METHODS)
RUNS = 2 * RUNS_DEFAULT + 2 * SEEDS * len(LEARNING)
CLI_ARGS = [
    "reproduce", "--robot", "scara", "--via-times", VIA, "--seeds", str(SEEDS),
    "--updates", str(UPDATES), "--quiet", "--no-figures",
]  # fmt: skip


def small_grid(profile: str = "default") -> Grid:
    return make_grid(
        "scara",
        via_times=parse_times(VIA),
        seeds=SEEDS,
        options={"updates": UPDATES},
        profile=profile,
    )


def small_grids() -> list[Grid]:
    """The three profiles' grids, as `reproduce` runs them by default."""
    return [small_grid(), small_grid("eq31"), small_grid("paper")]


def tables(out: Path) -> tuple[bytes, ...]:
    names = ("table.md", "table.csv", "table-eq31.csv", "table-paper.csv")
    return tuple((out / n).read_bytes() for n in names)


def quiet(*args) -> None:
    """A `log` that prints nothing."""
