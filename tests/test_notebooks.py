"""Every teaching notebook in tutorials/ runs from start to end (nbclient, a fresh kernel, an empty directory).

The documentation's build (``make docs``) executes the notebooks too, once, and
keeps the executed copies.  A copy that is the run of the notebook and package
as they are now (``docs/notebook_runs.py`` compares fingerprints) is checked
here for errors instead of running the notebook a second time; without one
(no docs build, or a notebook or the package changed since) the notebook runs
here.  ``.ci/run`` builds the docs before ``make test``, so each notebook runs
once there and is checked either way.
"""
import importlib.util
import pathlib

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

ROOT = pathlib.Path(__file__).resolve().parent.parent
TUTORIALS = ROOT / "tutorials"
NOTEBOOKS = sorted(TUTORIALS.glob("*.ipynb"))


def _notebook_runs():
    """docs/notebook_runs.py, the docs build's record of its notebook runs (None without it)."""
    path = ROOT / "docs" / "notebook_runs.py"
    if not path.exists():
        return None
    spec = importlib.util.spec_from_file_location("notebook_runs", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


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
    runs = _notebook_runs()
    executed = runs.executed_run(path) if runs is not None else None
    if executed is not None:  # the docs build ran this notebook, as it is, with this package
        assert not runs.errors(executed), f"{path.name}: an error in the docs build's run"
        return
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.setenv("NUMBA_NUM_THREADS", "1")  # two notebooks run side by side under pytest -n 2
    client = nbclient.NotebookClient(
        notebook, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    )
    client.execute()
    errors = [o for c in notebook.cells if c.cell_type == "code" for o in c.outputs if o.output_type == "error"]
    assert not errors
