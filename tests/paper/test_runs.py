"""runs.jsonl: a torn line is not a run, and a resumed sweep writes the same table."""

import json

from _sweep import RUNS, quiet, small_grids, tables

from alts_pin.paper.reproduce import reproduce
from alts_pin.paper.runs import RUNS_FILE, load_runs, repair


def _record(key: str, x: float) -> dict:
    cost = {"total": x, "terms": {}, "initial": x}
    settings = {"seed": 0}
    return {
        "key": key, "settings": settings, "cost": cost, "trajectory_cost": x,
        "via_error_rad": 0.0, "curve": {},
    }  # fmt: skip


def test_a_torn_line_is_skipped_and_cut_and_kept_aside(tmp_path):
    path = tmp_path / RUNS_FILE
    a, b = _record("a", 1), _record("b", 2)
    first = _record("a", 0)
    path.write_text("\n".join(json.dumps(r) for r in (first, a, b)) + "\n" + '{"key": "c"')
    assert load_runs(path) == {"a": first, "b": b}  # the first of a key wins; no torn line
    repair(path)
    assert path.read_text().endswith(json.dumps(b) + "\n")
    assert (tmp_path / f"{RUNS_FILE}.damaged").read_text() == '{"key": "c"\n'
    assert load_runs(tmp_path / "missing.jsonl") == {}


def test_damaged_lines_are_skipped_with_their_line_number(tmp_path):
    path = tmp_path / RUNS_FILE
    good = _record("g", 3)
    no_cost = {k: v for k, v in _record("n", 1).items() if k != "cost"}
    nan_cost = dict(_record("m", 1), cost={"total": float("nan")})
    lines = [
        json.dumps(good).encode(),
        b'{"key": "x", "\xff\xfe": 1}',
        json.dumps(no_cost).encode(),
        b"[1, 2]",
        b"{not json",
        json.dumps(nan_cost).encode(),
    ]
    path.write_bytes(b"\n".join(lines) + b"\n")
    said = []
    assert load_runs(path, warn=said.append) == {"g": good}
    assert [w.split(": ", 1)[1].split(" skipped")[0] for w in said] == [
        f"line {n}" for n in (2, 3, 4, 5, 6)
    ]
    assert "not UTF-8" in said[0] and "no valid 'cost'" in said[1] and "cost.total" in said[4]
    assert path.read_bytes() == b"\n".join(lines) + b"\n"  # never rewritten


def test_a_truncated_runs_file_resumes_to_the_same_table(reference_dir, tmp_path):
    lines = (reference_dir / RUNS_FILE).read_text().splitlines(keepends=True)
    assert len(lines) == RUNS
    # 11 whole lines and half of the 12th: a kill in the middle of a write
    (tmp_path / RUNS_FILE).write_text("".join(lines[:11]) + lines[11][: len(lines[11]) // 2])
    stats, _, _ = reproduce(small_grids(), tmp_path, jobs=1, quiet=True, figures=False, log=quiet)
    assert (stats.done_before, stats.computed) == (11, RUNS - 11)
    assert tables(tmp_path) == tables(reference_dir)
    kept = (tmp_path / RUNS_FILE).read_text().splitlines()
    assert len(kept) == RUNS and all(json.loads(x)["key"] for x in kept)
