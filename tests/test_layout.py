"""The checkout holds what the project is made of: no command output committed at its root."""

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# every file and folder the repository keeps at its root
KNOWN = {
    ".ci", ".gitignore", "Makefile", "README.md", "alts_pin", "benchmarks", "docs", "notebooks",
    "pyproject.toml", "robots", "tests",
}  # fmt: skip


def test_no_stray_output_at_the_root():
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout (or no git): the tracked files cannot be listed")
    listed = subprocess.run(
        ["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout.split()
    roots = {name.split("/")[0] for name in listed}
    assert roots - KNOWN == set(), "tracked at the root but not part of the project"
