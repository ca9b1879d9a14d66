"""Sphinx configuration of the landlab_avalanche documentation (``make docs``).

Before Sphinx reads anything, this file writes the pages that come from the
code (all git-ignored):

* ``docs/api/*.rst``: one page per public module (``docs/api_pages.py``);
* ``docs/_generated/parameters.md``: the parameter and run-file reference, from
  ``landlab_avalanche.parameters.reference_markdown()``;
* ``docs/_generated/cli_help.md``: what ``landlab-avalanche COMMAND --help`` prints;
* ``docs/tutorials/*.ipynb``: the six teaching notebooks of ``tutorials/``,
  copied with a fingerprint of their cells and of the package, which myst-nb
  executes once per build (``docs/notebook_runs.py`` says how the notebook test
  reuses that run).
"""
import inspect
import os
import pathlib
import sys

DOCS = pathlib.Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(ROOT))  # the package of this checkout (an editable install points here too)
sys.path.insert(0, str(DOCS))

import landlab_avalanche  # noqa: E402
import api_pages  # noqa: E402
import notebook_runs  # noqa: E402

# the notebooks' kernels inherit this process's environment: figures inline, whatever the caller set
os.environ["MPLBACKEND"] = "module://matplotlib_inline.backend_inline"
# the kernel imports the package from this checkout even where another copy is installed
os.environ["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))

GENERATED = DOCS / "_generated"  # pages included by others, not documents of their own


def _write_if_changed(path, text):
    """Write ``text`` unless the file already holds it (Sphinx reads again the files that are newer)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.exists() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")


def _cli_help():
    """``landlab-avalanche --help`` and each command's, as Markdown (the parser's own text, 88 columns)."""
    import argparse

    from landlab_avalanche.cli import build_parser

    columns = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = "88"  # argparse wraps to the terminal's width
    try:
        parser = build_parser()
        commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        parts = [("landlab-avalanche", parser)] + [(f"landlab-avalanche {name}", sub)
                                                   for name, sub in commands.choices.items()]
        text = []
        for title, sub in parts:
            text += [f"### `{title}`", "", "```text", sub.format_help().rstrip(), "```", ""]
        return "\n".join(text)
    finally:
        if columns is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = columns


def _parameter_reference():
    """Every keyword of AvalancheFlow and every table and key of a run file, from the package's table."""
    from landlab_avalanche.config import run_file_markdown
    from landlab_avalanche.parameters import reference_markdown

    return reference_markdown() + "\n" + run_file_markdown()


WITH_PACKAGE_BASES = api_pages.write_pages(DOCS / "api")
notebook_runs.copy_notebooks()
_write_if_changed(GENERATED / "cli_help.md", _cli_help())
_write_if_changed(GENERATED / "parameters.md", _parameter_reference())

project = "landlab_avalanche"
author = "the landlab_avalanche developers"
copyright = "2026, " + author
version = release = landlab_avalanche.__version__

extensions = [
    "myst_nb",  # Markdown pages (myst-parser) and the notebooks, executed
    "numpydoc",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
]

# .rst first: autosummary writes its stub pages with the first suffix
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}
root_doc = "index"
exclude_patterns = ["_build", "_generated", "Thumbs.db", ".DS_Store", "README.md"]
templates_path = ["_templates"]

# --- Markdown -----------------------------------------------------------
myst_enable_extensions = ["dollarmath", "colon_fence", "deflist"]
myst_heading_anchors = 3

# --- notebooks: executed once per build, a failing cell fails the build ---
nb_execution_mode = "force"
nb_execution_timeout = 300  # seconds per cell; each notebook runs in well under a minute
nb_execution_raise_on_error = True
nb_execution_show_tb = True
nb_execution_in_temp = True  # the notebooks write their files where they run
nb_merge_streams = True

# --- API reference ---------------------------------------------------------
autosummary_generate = True
autosummary_imported_members = False
autosummary_context = {"with_package_bases": WITH_PACKAGE_BASES}  # see _templates/autosummary/class.rst
autodoc_default_options = {"member-order": "bysource"}
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

def _constructor_signature(app, what, name, obj, options, signature, return_annotation):
    """A Landlab component's signature is its ``__init__``'s: ``Component.__new__(cls, *args, **kwds)`` hides it."""
    if what == "class" and signature == "(*args, **kwds)" and "__init__" in vars(obj):
        parameters = list(inspect.signature(obj.__init__).parameters.values())[1:]
        return str(inspect.Signature(parameters)), return_annotation
    return None


def setup(app):
    app.connect("autodoc-process-signature", _constructor_signature)


# --- HTML ---------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"landlab_avalanche {release}"
html_static_path = ["_static"]
html_css_files = ["custom.css"]
html_theme_options = {
    "navigation_depth": 3,
    "show_toc_level": 2,
    "navbar_align": "left",
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version"],
    # pages of wide tables keep the whole width for them
    "secondary_sidebar_items": {
        "**": ["page-toc", "sourcelink"],
        "user-guide/reference": [],
        "verification": [],
    },
}
html_sidebars = {page: [] for page in ("index", "getting-started", "verification", "performance", "changelog")}
html_show_sourcelink = True
