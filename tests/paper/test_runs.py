"""runs.jsonl: a torn line is not a run, and a resumed sweep writes the same table."""

import json

from _sweep import quiet, small_grid, tables

from alts_pin.paper.reproduce import reproduce
from alts_pin.paper.runs import RUNS_FILE, load_runs, repair


def test_a_torn_line_is_skipped_and_cut(tmp_path):
    path = tmp_path / RUNS_FILE
    a, b = {"key": "a", "x": 1}, {"key": "b", "x": 2}
    first = {"key": "a", "x": 0}
    path.write_text("\n".join(json.dumps(r) for r in (first, a, b)) + "\n" + '{"key": "c"')
    assert load_runs(path) == {"a": first, "b": b}  # the first of a key wins; no torn line
    repair(path)
    assert path.read_text().endswith(json.dumps(b) + "\n")
    assert load_runs(tmp_path / "missing.jsonl") == {}


def test_a_truncated_runs_file_resumes_to_the_same_table(reference_dir, tmp_path):
    lines = (reference_dir / RUNS_FILE).read_text().splitlines(keepends=True)
    assert len(lines) == 32
    # 11 whole lines and half of the 12th: a kill in the middle of a write
    (tmp_path / RUNS_FILE).write_text("".join(lines[:11]) + lines[11][: len(lines[11]) // 2])
    stats, _, _ = reproduce(small_grid(), tmp_path, jobs=1, quiet=True, figures=False, log=quiet)
    assert (stats.done_before, stats.computed) == (11, 21)
    assert tables(tmp_path) == tables(reference_dir)
    kept = (tmp_path / RUNS_FILE).read_text().splitlines()
    assert len(kept) == 32 and all(json.loads(x)["key"] for x in kept)
