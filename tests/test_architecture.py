"""The floors of the house (docs/architecture.md): imports run downward only, read from the code."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "alts_pin"

# floor of each top-level module or sub-package; a module imports only from its floor or below
FLOORS = {
    "errors": 0,
    "core": 1,
    **dict.fromkeys(
        ("files", "robot", "urdf", "urdfgen", "tasks", "demo", "limits", "result", "export"), 2
    ),
    **dict.fromkeys(("ik", "chains", "description", "reach", "urdfdoc", "meshes", "arguments"), 2),
    **dict.fromkeys(("problems", "landmarks", "taskfile"), 2),
    **dict.fromkeys(("obstacles", "capsules", "kinematics", "distance", "pairs", "proximity"), 2),
    **dict.fromkeys(("clearance", "collision", "collision_scene", "collision_report"), 2),
    **dict.fromkeys(("checks", "planner", "retime"), 2),
    **dict.fromkeys(("plots", "viz", "paper"), 3),
    **dict.fromkeys(("cli", "__main__"), 4),
}
# on floor 3, the drawing faces must not reach the paper wing; the paper wing may draw with plots
FORBIDDEN = {"plots": {"paper", "viz"}, "viz": {"paper", "plots"}, "paper": {"viz"}}


def _modules() -> list[Path]:
    return sorted(
        p for p in PACKAGE.rglob("*.py") if p.name != "__init__.py" or p.parent != PACKAGE
    )


def _top(path: Path) -> str:
    return path.relative_to(PACKAGE).parts[0].removesuffix(".py")


def _targets(path: Path) -> list[tuple[int, str]]:
    """(line, top-level name inside alts_pin) of every import of the package's own code; "" is
    the package's __init__ itself."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    here = path.relative_to(PACKAGE).with_suffix("").parts
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name == "alts_pin" or a.name.startswith("alts_pin."):
                    out.append((node.lineno, [*a.name.split("."), ""][1]))
        elif isinstance(node, ast.ImportFrom):
            if node.level == 0:
                if node.module and node.module.split(".")[0] == "alts_pin":
                    parts = node.module.split(".")[1:]
                else:
                    continue
            else:
                base = list(here[: len(here) - node.level])
                parts = base + (node.module.split(".") if node.module else [])
            if parts:
                out.append((node.lineno, parts[0]))
            else:  # `from . import x` at the top: x must be a module, not a name of __init__
                for a in node.names:
                    is_module = (PACKAGE / f"{a.name}.py").exists() or (PACKAGE / a.name).is_dir()
                    out.append((node.lineno, a.name if is_module else ""))
    return out


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_imports_run_downward(path):
    me = _top(path)
    assert me in FLOORS, f"{me} has no floor: add it to docs/architecture.md and FLOORS"
    for line, target in _targets(path):
        where = f"{path.relative_to(PACKAGE)}:{line}"
        assert target, f"{where} imports from the package's __init__"
        assert target in FLOORS, f"{where} imports {target}, which has no floor"
        if target == me:
            continue
        assert FLOORS[target] <= FLOORS[me], f"{where}: {me} imports {target}, a floor above it"
        assert target not in FORBIDDEN.get(me, ()), f"{where}: {me} must not import {target}"


def test_the_checker_sees_a_violation(tmp_path):
    bad = PACKAGE / "core" / "_probe_for_test.py"
    bad.write_text("from ..planner import plan\nfrom ... import alts_pin\n")
    try:
        assert (1, "planner") in _targets(bad)
        with pytest.raises(AssertionError, match="a floor above it"):
            test_imports_run_downward(bad)
    finally:
        bad.unlink()
