"""The uninterrupted reference sweep, computed once for every paper-wing test that compares."""

from pathlib import Path

import pytest
from _sweep import RUNS, quiet, small_grids

from alts_pin.paper.reproduce import reproduce


@pytest.fixture(scope="session")
def reference_dir(tmp_path_factory) -> Path:
    """The uninterrupted sweep, in one process."""
    out = tmp_path_factory.mktemp("sweep_jobs1")
    stats, _, _ = reproduce(small_grids(), out, jobs=1, quiet=True, figures=False, log=quiet)
    assert stats.computed == stats.total == RUNS
    return out
