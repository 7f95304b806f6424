"""Tables: only the grid's runs count, and methods are named by their `Method.label`."""

import shutil

from _sweep import UPDATES, quiet, small_grid

from alts_pin.paper.grid import make_grid
from alts_pin.paper.reproduce import reproduce
from alts_pin.paper.runs import RUNS_FILE, load_runs
from alts_pin.paper.tables import summarize, table_csv, table_markdown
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


def test_every_run_has_its_certificate_in_the_tables(reference_dir):
    records = load_runs(reference_dir / RUNS_FILE)
    for rec in records.values():
        o = rec["optimality"]
        assert set(o) == {
            "optimum", "basis_term", "bound", "optimizer_gap", "basis_gap", "via_error",
            "acceleration", "smooth_bound", "smoothness", "kind", "gradient_norm",
        }  # fmt: skip
        assert o["smoothness"] >= 1 - 1e-9  # nothing through the same points is smoother
        assert o["bound"] <= o["optimum"] <= rec["cost"]["total"] * (1 + 1e-9)
    text = (reference_dir / "table.md").read_text()
    section = text.split("## Distance to the optimum of its basis (certificate)")[1]
    section = section.split("\n## ")[0]
    mean = next(line for line in section.splitlines() if line.startswith("| **Mean**"))
    cells = [c.strip() for c in mean.strip("|").split("|")][1:]
    assert len(cells) == len(METHODS)
    by_method = dict(zip(METHODS, cells, strict=True))
    assert by_method["ilwr-exact"].startswith("1.00× · ") and by_method["ilwr-exact"].endswith("%")
    assert "alts_pin.paper.reference" in text and "alts_pin.reference." not in text
    # table.csv: the gaps of every method, and the exact methods' cost is their optimum
    head, *rows = (reference_dir / "table.csv").read_text().splitlines()
    cols = head.split(",")
    for m in METHODS:
        assert f"{m}_optimizer_gap_mean" in cols and f"{m}_basis_gap_mean" in cols
    mean_row = dict(zip(cols, rows[-1].split(","), strict=True))
    assert abs(float(mean_row["ilwr-exact_optimizer_gap_mean"])) < 1e-9
    assert float(mean_row["ilwr-pi2_optimizer_gap_mean"]) > 0.01
    assert float(mean_row["alts-exact_basis_gap_mean"]) <= float(
        mean_row["ilwr-exact_basis_gap_mean"]
    ) * (1 + 1e-9)


def test_records_from_before_the_certificate_give_a_dash(reference_dir, tmp_path):
    records = load_runs(reference_dir / RUNS_FILE)
    old = {k: {kk: vv for kk, vv in r.items() if kk != "optimality"} for k, r in records.items()}
    summary = summarize(small_grid(), old)
    assert summary.mean["alts"].optimizer_gap is None
    text = table_markdown(summary)
    section = text.split("(certificate)")[1].split("\n## ")[0]
    assert "| **Mean** | " + " | ".join("—" for _ in METHODS) + " |" in section
    mean_row = table_csv(summary).splitlines()[-1].split(",")
    assert mean_row[-2:] == ["", ""]  # the last method's two gaps: empty
