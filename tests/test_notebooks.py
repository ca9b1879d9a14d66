"""Every teaching notebook in tutorials/ runs from start to end (nbclient, a fresh kernel, an empty directory)."""
import pathlib

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

TUTORIALS = pathlib.Path(__file__).resolve().parent.parent / "tutorials"
NOTEBOOKS = sorted(TUTORIALS.glob("*.ipynb"))


def test_the_six_teaching_notebooks_are_there_and_in_the_readme():
    names = [p.name for p in NOTEBOOKS]
    assert len(names) == 6, names
    readme = (TUTORIALS.parent / "README.md").read_text(encoding="utf-8")
    index = (TUTORIALS / "README.md").read_text(encoding="utf-8")
    for name in names:
        assert f"(tutorials/{name})" in readme and f"({name})" in index, name


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs_end_to_end(path, tmp_path, monkeypatch):
    notebook = nbformat.read(path, as_version=4)
    # committed without outputs, so a diff shows only what changed in the text
    for cell in notebook.cells:
        if cell.cell_type == "code":
            assert not cell.outputs and cell.execution_count is None, f"{path.name}: commit without outputs"
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.setenv("NUMBA_NUM_THREADS", "1")  # two notebooks run side by side under pytest -n 2
    client = nbclient.NotebookClient(
        notebook, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    )
    client.execute()
    errors = [o for c in notebook.cells if c.cell_type == "code" for o in c.outputs if o.output_type == "error"]
    assert not errors
