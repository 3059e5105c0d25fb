"""Execute experiments/notebooks/quickstart.ipynb, so that it cannot rot.

The kernel is this interpreter (``sys.executable``), registered as a temporary kernelspec, so the
notebook runs in the same environment as the tests whether or not a venv is activated. The
notebook's results cell is pointed at an empty temporary folder, so it makes its own quick run, which its
last cell removes (the kernel's TMPDIR is a folder of the test, checked empty of it at the end).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")

NOTEBOOK = Path(__file__).resolve().parents[1] / "experiments" / "notebooks" / "quickstart.ipynb"
KERNEL = "hexa_gym_test_python"


@pytest.mark.slow
def test_quickstart_notebook_runs(tmp_path, monkeypatch):
    spec_dir = tmp_path / "jupyter" / "kernels" / KERNEL
    spec_dir.mkdir(parents=True)
    spec = {"argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
            "display_name": "hexa_gym tests", "language": "python"}  # fmt: skip
    (spec_dir / "kernel.json").write_text(json.dumps(spec))
    monkeypatch.setenv("JUPYTER_PATH", str(tmp_path / "jupyter"))
    monkeypatch.setenv("HEXA_GYM_RESULTS", str(tmp_path / "no_results_here"))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    scratch = tmp_path / "tmp"  # the kernel's temporary folder: the notebook must leave nothing there
    scratch.mkdir()
    monkeypatch.setenv("TMPDIR", str(scratch))

    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(
        nb, kernel_name=KERNEL, timeout=180, resources={"metadata": {"path": str(NOTEBOOK.parent)}}
    )
    client.execute()
    text = "".join(
        out.get("text", "") for cell in nb.cells if cell.cell_type == "code" for out in cell.get("outputs", [])
    )
    assert "crashed: False" in text
    assert "runs from" in text
    images = sum(1 for c in nb.cells for o in c.get("outputs", []) if "image/png" in o.get("data", {}))
    assert images >= 3  # the take-off under wind, the video frames, the comparison
    assert "removed " in text and not list(scratch.glob("hexa_gym_quick_*"))
