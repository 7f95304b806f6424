"""Start-up: importing alts_pin and planning load none of the heavy libraries a plan does not
need (issue 9: `scipy.signal` and scikit-learn cost ~0.85 s per process; meshcat and matplotlib
only draw). Each check runs in a fresh interpreter, so nothing imported by other tests counts."""

import json
import subprocess
import sys

import pytest

HEAVY = ("scipy.signal", "sklearn", "meshcat", "matplotlib")


def _loaded_after(code: str) -> dict:
    """The HEAVY modules loaded (True/False each) in a fresh interpreter after running code."""
    probe = f"{code}\nimport json, sys\nprint(json.dumps({{m: m in sys.modules for m in {HEAVY}}}))"
    out = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, check=True, timeout=300
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_import_alts_pin_loads_no_heavy_library():
    assert _loaded_after("import alts_pin") == dict.fromkeys(HEAVY, False)


@pytest.mark.parametrize("method", ["ilwr-pi2", "alts"])
def test_planning_loads_no_heavy_library(method):
    code = (
        "import alts_pin\n"
        f"alts_pin.plan(alts_pin.paper_task('ur5', via=1.5), {method!r}, seed=0, updates=30)"
    )
    assert _loaded_after(code) == dict.fromkeys(HEAVY, False)


def test_the_plan_command_loads_no_heavy_library(tmp_path):
    out = tmp_path / "r.json"
    code = (
        "import io, contextlib\n"
        "from alts_pin.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    code = main(['plan', '--urdf', 'ur5', '--via', '1.5', '--method', 'ilwr-pi2',\n"
        f"                 '--updates', '5', '--json', {str(out)!r}])\n"
        "assert code == 0, code"
    )
    assert _loaded_after(code) == dict.fromkeys(HEAVY, False)
    assert out.exists()
