"""The runtime install plans and exports; the extras' commands say which extra they need.

A fresh interpreter is given an import hook that hides every module of the extras (as a
`pip install alts-pin` without `[viz]`, `[paper]` or `[dask]` would lack them)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from alts_pin.cli.common import EXTRAS

HIDE = sorted({m for modules in EXTRAS.values() for m in modules} | {"umsgpack", "zmq", "PIL"})

RUN = """
import importlib.abc, sys
class Hide(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in {hide!r}:
            raise ModuleNotFoundError(f"No module named {{name!r}}", name=name)
sys.meta_path.insert(0, Hide())
import importlib.util
real = importlib.util.find_spec
importlib.util.find_spec = lambda n, *a: None if n.split(".")[0] in {hide!r} else real(n, *a)
from alts_pin.cli import main
code = main({argv!r})
print("loaded:", sorted(m for m in {hide!r} if m in sys.modules))
sys.exit(code)
"""


def _run(argv: list[str], cwd, hide: list[str] = HIDE) -> subprocess.CompletedProcess:
    code = RUN.format(hide=hide, argv=argv)
    return subprocess.run(
        [sys.executable, "-c", code], cwd=cwd, capture_output=True, text=True, timeout=300
    )


def test_runtime_alone_plans_and_exports(tmp_path):
    argv = ["plan", "--urdf", "ur5", "--via", "1.5", "--method", "ilwr-exact"]
    argv += ["--json", "r.json", "--csv", "r.csv", "--trajectory", "r.yaml"]
    done = _run(argv, tmp_path)
    assert done.returncode == 0, done.stderr
    assert "loaded: []" in done.stdout
    assert json.loads((tmp_path / "r.json").read_text())["method"] == "ilwr-exact"
    assert (tmp_path / "r.csv").read_text().count("\n") == 502  # header + 501 steps
    assert (tmp_path / "r.yaml").read_text().startswith("header:")


@pytest.mark.parametrize(
    ("extra", "argv"),
    [
        ("viz", ["plan", "--urdf", "scara", "--html", "p.html"]),
        ("paper", ["plan", "--urdf", "scara", "--plot", "p.png"]),
        ("paper", ["reproduce", "--robot", "scara", "--quick"]),
        ("dask", ["reproduce", "--robot", "scara", "--quick", "--scheduler", "tcp://127.0.0.1:9"]),
    ],
)
def test_an_extra_command_names_its_extra(extra, argv, tmp_path):
    # [dask] alone missing: the paper wing is there, the cluster's client is not
    done = _run(argv, tmp_path, list(EXTRAS["dask"]) if extra == "dask" else HIDE)
    assert done.returncode == 1
    assert done.stderr.strip().splitlines() == [
        next(line for line in done.stderr.splitlines() if line.startswith("alts-pin: error:"))
    ]
    assert f"pip install 'alts-pin[{extra}]'" in done.stderr
    assert list(tmp_path.iterdir()) == []  # refused before any work, no file left
