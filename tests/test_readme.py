"""The README's examples do what it says: each plan command passes its own checks (exit 0, no
warning), the `--strict` example fails as shown, and the Python example runs."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from alts_pin.cli import main

README = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")


def _section(title: str) -> str:
    return README.split(f"## {title}\n", 1)[1].split("\n## ", 1)[0]


def _commands(text: str) -> list[str]:
    """The `alts-pin plan` lines of the fenced blocks of `text` (comments dropped)."""
    blocks = re.findall(r"```\n(.*?)```", text, re.S)
    lines = [line.split("#")[0].strip() for b in blocks for line in b.splitlines()]
    return [line for line in lines if line.startswith("alts-pin plan")]


PLANNING = _commands(_section("Planning"))


def test_the_readme_has_the_examples_this_test_runs():
    assert len(PLANNING) == 5 and "--strict" in PLANNING[-1]


@pytest.mark.parametrize("line", PLANNING)
def test_each_plan_example_passes_its_checks(line, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)  # the files it writes land here
    assert main(shlex.split(line)[1:]) == 0
    out, err = capsys.readouterr()
    assert "warning" not in err and "error" not in err, err
    if line == PLANNING[0]:  # the certificate and smoothness the README quotes for it
        quoted = re.search(r"```\n(cost [^\n]*\nsmoothness: [^\n]*)\n```", README).group(1)
        assert quoted in out


def test_the_strict_example_fails_as_shown(tmp_path, monkeypatch, capsys):
    shown = re.search(
        r"\$ (alts-pin plan [^\n]*--strict)\n\.\.\.\n(.*?)\n\$ echo \$\?\n(\d+)", README, re.S
    )
    assert shown, "the README's --strict example"
    monkeypatch.chdir(tmp_path)
    assert main(shlex.split(shown.group(1))[1:]) == int(shown.group(3))
    got = capsys.readouterr()
    lines = shown.group(2).strip().splitlines()
    said = [x for x in lines if x.startswith("alts-pin: ")]  # stderr's; the rest ends stdout
    printed = [x for x in lines if not x.startswith("alts-pin: ")]
    assert got.err.strip().splitlines() == said
    assert got.out.strip().splitlines()[-len(printed) :] == printed


def test_the_python_example_runs(tmp_path, monkeypatch, capsys):
    code = re.search(r"```python\n(.*?)```", _section("Planning"), re.S).group(1)
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md", "exec"), {})
    out = capsys.readouterr().out
    assert out.startswith("Result('scara', 'alts', seed 0: ok;")
    assert {p.name for p in tmp_path.iterdir()} == {"scara.json", "scara.csv"}
