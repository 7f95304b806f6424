"""Timing primitives of the benchmarks: interleaved samples, their median and range, a fitted
power law, and the fixed-width tables run.py prints. Pure stdlib + numpy (the peer venv's
timing script has its own copy of the two lines it needs)."""

import math
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Stat:
    """Median and range of repeated samples (any unit)."""

    median: float
    lo: float
    hi: float
    n: int

    @classmethod
    def of(cls, samples: list[float]) -> "Stat":
        return cls(statistics.median(samples), min(samples), max(samples), len(samples))

    def scaled(self, k: float) -> "Stat":
        return Stat(self.median * k, self.lo * k, self.hi * k, self.n)

    def text(self) -> str:
        """`median [min–max]`, 3 significant figures."""
        return f"{num(self.median)} [{num(self.lo)}–{num(self.hi)}]"

    def to_dict(self) -> dict:
        return {"median": self.median, "min": self.lo, "max": self.hi, "n": self.n}


def num(x: float) -> str:
    """A figure with 3 significant digits and no exponent for the usual ranges."""
    if not math.isfinite(x):
        return str(x)
    a = abs(x)
    if a >= 100:
        return f"{x:.0f}"
    if a >= 10:
        return f"{x:.1f}"
    if a >= 1:
        return f"{x:.2f}"
    return f"{x:.3g}"


def calibrate(fn: Callable[[], object], target_s: float) -> int:
    """Calls per sample so that one sample lasts about `target_s` (after one warm-up call)."""
    fn()  # warm-up: caches, lazy imports, first-call allocations
    t0 = time.perf_counter()
    fn()
    once = time.perf_counter() - t0
    return max(1, round(target_s / max(once, 1e-9)))


def sample(fn: Callable[[], object], number: int) -> float:
    """Mean seconds per call over `number` back-to-back calls."""
    t0 = time.perf_counter()
    for _ in range(number):
        fn()
    return (time.perf_counter() - t0) / number


def interleaved(
    cases: dict[str, Callable[[], object]],
    repeats: int,
    target_s: float,
    each_round: Callable[[int], None] | None = None,
) -> dict[str, list[float]]:
    """Seconds per call of every case, `repeats` rounds, one sample of each case per round, so
    a slow spell of the (shared) machine hits all cases alike. `each_round(r)` runs after the
    in-process samples of round r (the peers' subprocess round)."""
    numbers = {name: calibrate(fn, target_s) for name, fn in cases.items()}
    out: dict[str, list[float]] = {name: [] for name in cases}
    for r in range(repeats):
        for name, fn in cases.items():
            out[name].append(sample(fn, numbers[name]))
        if each_round is not None:
            each_round(r)
    return out


def slope(sizes: list[float], times: list[float]) -> float:
    """Least-squares slope of log(time) against log(size): the measured scaling exponent."""
    return float(np.polyfit(np.log(sizes), np.log(times), 1)[0])


def table(headers: list[str], rows: list[list[str]]) -> str:
    """Left-aligned first column, right-aligned others, two spaces between columns."""
    widths = [max(len(r[i]) for r in [headers, *rows]) for i in range(len(headers))]

    def line(cells):
        first = cells[0].ljust(widths[0])
        rest = [c.rjust(w) for c, w in zip(cells[1:], widths[1:], strict=True)]
        return "  ".join([first, *rest]).rstrip()

    rule = "  ".join("-" * w for w in widths)
    return "\n".join([line(headers), rule, *(line(r) for r in rows)])
