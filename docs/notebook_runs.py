"""The teaching notebooks as the documentation executes them, and how the notebook test reuses that run.

The notebooks in ``tutorials/`` are committed without outputs.  The docs build
(``docs/conf.py``) copies each into ``docs/tutorials/`` and myst-nb executes the
copy once, writing it with its outputs to ``docs/_build/jupyter_execute/``.
``tests/test_notebooks.py`` then reads that executed copy instead of running the
notebook a second time, but only when it is the run of what is checked out now:

* each copy carries, in its metadata (key :data:`KEY`), a fingerprint of the
  notebook's cells and of every source file of the package (``*.py``, ``*.pyx``,
  ``*.pxd`` under ``landlab_avalanche/``);
* a change to the notebook or to the package changes the copy, so Sphinx
  reads it again and myst-nb executes it again;
* the test takes an executed copy only if its fingerprint is the one of the
  tree it runs in, every code cell ran, and no output is an error; otherwise
  it executes the notebook itself.

So ``make test`` alone still runs every notebook, and ``make docs`` followed by
``make test`` (as ``.ci/run`` does) runs each of them once.
"""
import hashlib
import json
import pathlib

ROOT = pathlib.Path(__file__).resolve().parent.parent
TUTORIALS = ROOT / "tutorials"
#: Where the docs build puts the notebooks it shows (git-ignored copies).
COPIES = ROOT / "docs" / "tutorials"
#: Where myst-nb writes the executed notebooks (beside the HTML output).
EXECUTED = ROOT / "docs" / "_build" / "jupyter_execute" / "tutorials"
#: The metadata key of the fingerprint in a copy.
KEY = "landlab_avalanche_docs"
_PACKAGE_SUFFIXES = (".py", ".pyx", ".pxd")


def _source(cell):
    source = cell["source"]
    return source if isinstance(source, str) else "".join(source)


def _cells(notebook):
    return [{"cell_type": c["cell_type"], "source": _source(c)} for c in notebook["cells"]]


def package_digest():
    """SHA-256 of the package's source files (path and content, in sorted order)."""
    digest = hashlib.sha256()
    package = ROOT / "landlab_avalanche"
    for path in sorted(p for p in package.rglob("*") if p.suffix in _PACKAGE_SUFFIXES and p.is_file()):
        digest.update(path.relative_to(ROOT).as_posix().encode())
        digest.update(b"\0")
        digest.update(path.read_bytes())
        digest.update(b"\0")
    return digest.hexdigest()


def fingerprint(notebook, package=None):
    """The fingerprint of a notebook (a dict as json loads it) run with the package as checked out."""
    digest = hashlib.sha256(json.dumps(_cells(notebook), sort_keys=True).encode())
    digest.update((package or package_digest()).encode())
    return digest.hexdigest()


def copy_notebooks():
    """Copy every ``tutorials/*.ipynb`` into :data:`COPIES` with its fingerprint; returns their names.

    A copy is rewritten only when its text changes, so that Sphinx, which reads
    again the documents whose files are newer than its last build, executes
    again exactly the notebooks whose cells or package changed.  Copies of
    notebooks that no longer exist are removed.
    """
    COPIES.mkdir(parents=True, exist_ok=True)
    package = package_digest()
    names = []
    for source in sorted(TUTORIALS.glob("*.ipynb")):
        notebook = json.loads(source.read_text(encoding="utf-8"))
        notebook.setdefault("metadata", {})[KEY] = {"fingerprint": fingerprint(notebook, package)}
        text = json.dumps(notebook, indent=1, ensure_ascii=False) + "\n"
        target = COPIES / source.name
        if not target.exists() or target.read_text(encoding="utf-8") != text:
            target.write_text(text, encoding="utf-8")
        names.append(source.name)
    for stale in COPIES.glob("*.ipynb"):
        if stale.name not in names:
            stale.unlink()
    return names


def executed_run(source):
    """The docs build's executed copy of ``source`` (a path in tutorials/) if it is a run of this tree, else None.

    Returns the executed notebook (a dict) when its fingerprint matches the
    notebook and package as they are now and every code cell has run; the
    caller still checks its outputs for errors.
    """
    executed = EXECUTED / source.name
    if not executed.exists():
        return None
    notebook = json.loads(source.read_text(encoding="utf-8"))
    run = json.loads(executed.read_text(encoding="utf-8"))
    recorded = run.get("metadata", {}).get(KEY, {}).get("fingerprint")
    if recorded != fingerprint(notebook) or _cells(run) != _cells(notebook):
        return None
    if any(c["cell_type"] == "code" and _source(c).strip() and c.get("execution_count") is None
           for c in run["cells"]):
        return None
    return run


def errors(notebook):
    """The error outputs of an executed notebook (a dict or an nbformat node)."""
    return [o for c in notebook["cells"] if c["cell_type"] == "code"
            for o in c.get("outputs", []) if o.get("output_type") == "error"]
