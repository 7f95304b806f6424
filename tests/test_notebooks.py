"""Every notebook in notebooks/ runs top to bottom, headless, and shows what it promises.

The kernel is this interpreter (a kernelspec written to a temporary JUPYTER_PATH, so that a
user's own `python3` kernel is never picked up); nbclient stops it when a notebook ends, and
the test fails if any process it started (kernel, meshcat server) is left.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
from _viewing import kill_pids, owned_pids, tokened_env

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb"))
KERNEL = "alts-pin-tests"

# What each notebook must show: MIME types of its outputs, and texts somewhere in them.
EXPECT = {
    "01-quickstart": (
        {"text/html"},
        ["total cost", "mm from the landmark", "ok: True", "worst limit ratio", "wrote ur5.html"],
    ),
    "02-scara-two-via": ({"text/html", "image/png"}, ["via errors (rad)", "final centres"]),
    "03-your-urdf": ({"text/html"}, ["panda", "mm from the landmark"]),
    "04-reproduce": ({"text/markdown", "image/png"}, ["computed 8 runs", "computed 0 of 8"]),
}


@pytest.fixture(scope="module")
def kernel_dir(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("jupyter")
    spec = root / "kernels" / KERNEL
    spec.mkdir(parents=True)
    argv = [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"]
    kernel = {"argv": argv, "display_name": "alts-pin tests", "language": "python"}
    (spec / "kernel.json").write_text(json.dumps(kernel))
    return root


def test_every_notebook_is_checked_and_stripped():
    assert {p.stem for p in NOTEBOOKS} == set(EXPECT)
    for path in NOTEBOOKS:
        nb = nbformat.read(path, as_version=4)
        for cell in nb.cells:
            if cell.cell_type == "code":
                assert not cell.outputs and cell.execution_count is None, f"{path.name}: outputs"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs(path, kernel_dir, tmp_path, monkeypatch):
    monkeypatch.setenv("JUPYTER_PATH", str(kernel_dir))
    monkeypatch.setenv("OMP_NUM_THREADS", "1")  # as `make test`: 2 cores, no oversubscription
    nb = nbformat.read(path, as_version=4)
    client = nbclient.NotebookClient(
        nb,
        kernel_name=KERNEL,
        timeout=240,
        resources={"metadata": {"path": str(tmp_path)}},  # files the notebook writes go here
    )
    with tokened_env(monkeypatch) as token:
        try:
            client.execute()  # raises CellExecutionError on the first failing cell
        finally:
            left = owned_pids(token)
            kill_pids(left)
            assert not left, f"processes left by {path.name}: {left}"

    mimes: set[str] = set()
    texts: list[str] = []
    for cell in nb.cells:
        for out in cell.get("outputs", []):
            if out["output_type"] == "stream":
                texts.append(out["text"])
            for mime, value in out.get("data", {}).items():
                mimes.add(mime)
                texts.append(value if isinstance(value, str) else "")
    blob = "\n".join(texts)
    want_mimes, want_texts = EXPECT[path.stem]
    assert want_mimes <= mimes, f"{path.name}: outputs {sorted(mimes)}"
    for text in want_texts:
        assert text in blob, f"{path.name}: no {text!r} in the outputs"
    if "text/html" in want_mimes:  # the meshcat view is inline (srcdoc), not a server's iframe
        assert '<iframe srcdoc="' in blob and "MeshCat.Viewer" in blob
    # the viewer cells embed the light page: the saved notebook stays small (15 MB before)
    size = len(nbformat.writes(nb).encode())
    assert size < 5e6, f"{path.name} with its outputs is {size / 1e6:.1f} MB"
