"""A short fuzz pass over the CLI and the URDF loader in `make test` (tests/fuzz.py; a longer
run: `python tests/fuzz.py --cases 10000`). It runs in its own process with a memory cap."""

import json
import subprocess
import sys
from pathlib import Path

FUZZ = Path(__file__).parent / "fuzz.py"


def test_random_and_mutated_inputs_end_as_results_or_our_errors(tmp_path):
    proc = subprocess.run(
        [sys.executable, str(FUZZ), "--cases", "600", "--seconds", "50", "--seed", "7"],
        capture_output=True,
        text=True,
        timeout=240,
        cwd=tmp_path,
    )
    report = json.loads(proc.stdout)
    assert report["cases"]["cli"] > 100 and report["cases"]["urdf"] > 30, report["cases"]
    assert report["findings"] == [], json.dumps(report["findings"][:5], indent=1)
    assert proc.returncode == 0 and list(tmp_path.iterdir()) == []  # nothing left behind
