"""A short fuzz pass in `make test` (tests/fuzz.py; a longer run: `python tests/fuzz.py --cases
10000`): command lines, damaged and hostile URDFs, the public API, result files of any JSON
shape and joint names against the exports. It runs in its own process with a memory cap."""

import json
import subprocess
import sys
from pathlib import Path

FUZZ = Path(__file__).parent / "fuzz.py"


def test_random_and_mutated_inputs_end_as_results_or_our_errors(tmp_path):
    proc = subprocess.run(
        [sys.executable, str(FUZZ), "--cases", "600", "--seconds", "60", "--seed", "7"],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=tmp_path,
    )
    report = json.loads(proc.stdout)
    cases = report["cases"]
    assert cases["cli"] > 100 and cases["urdf"] > 30 and cases["hostile-urdf"] > 30, cases
    assert cases["api"] > 30 and cases["json"] > 15 and cases["names"] > 10, cases
    assert report["findings"] == [], json.dumps(report["findings"][:5], indent=1)
    assert proc.returncode == 0 and list(tmp_path.iterdir()) == []  # nothing left behind
