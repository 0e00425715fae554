"""Every notebook in notebooks/ executes top to bottom in its QUICK setting."""

from pathlib import Path

import pytest

NOTEBOOKS = sorted((Path(__file__).parents[1] / "notebooks").glob("*.ipynb"))


def test_there_are_notebooks():
    assert NOTEBOOKS


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_runs(path, tmp_path, monkeypatch):
    import nbformat
    from nbclient import NotebookClient

    monkeypatch.setenv("HITGEOM_QUICK", "1")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    # the long campaigns' tables (docs/paper/), which notebooks read from the source tree
    monkeypatch.setenv("HITGEOM_PAPER_TABLES", str(Path(__file__).parents[1] / "docs" / "paper"))
    nb = nbformat.read(path, as_version=4)
    NotebookClient(nb, timeout=900, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}).execute()
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []) if o.output_type == "error"]
    assert not errors
