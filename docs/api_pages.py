"""Write the API reference's module pages (``docs/api/*.rst``) from what each module makes public.

A module's public names are its ``__all__`` where it has one; otherwise the
functions and classes it defines and the constants it documents with a ``#:``
comment, none starting with an underscore.  Each object is documented once,
under the shortest of the public paths it has (``landlab_avalanche.AvalancheFlow``,
not ``landlab_avalanche.component.AvalancheFlow``); the other modules that
export it link to that page.  Classes and functions get a page of their own
(autosummary), constants are listed on their module's page.  The pages are
written at every build (git-ignored), so a function added to a module appears
in the reference without editing the docs.
"""
import importlib
import inspect
import pathlib
import pkgutil

from sphinx.pycode import ModuleAnalyzer

#: The sections of the reference and their modules, in the order of the index.
SECTIONS = [
    ("The package", [
        "landlab_avalanche",
        "landlab_avalanche.component",
        "landlab_avalanche.diagnostics",
        "landlab_avalanche.saved_state",
        "landlab_avalanche.secondary",
        "landlab_avalanche.barriers",
        "landlab_avalanche.coupling",
        "landlab_avalanche.fields",
    ]),
    ("Files in and out", [
        "landlab_avalanche.io",
        "landlab_avalanche.io.dem",
        "landlab_avalanche.io.release",
        "landlab_avalanche.io.dams",
        "landlab_avalanche.io.case",
        "landlab_avalanche.io.rasters",
        "landlab_avalanche.io.recorder",
        "landlab_avalanche.io.checkpoint",
    ]),
    ("Runs, results and pictures", [
        "landlab_avalanche.runout",
        "landlab_avalanche.plot",
        "landlab_avalanche.stop_rule",
        "landlab_avalanche.interrupt",
        "landlab_avalanche.progress",
        "landlab_avalanche.examples",
    ]),
    ("The command line, run files and ensembles", [
        "landlab_avalanche.cli",
        "landlab_avalanche.runs",
        "landlab_avalanche.config",
        "landlab_avalanche.parameters",
        "landlab_avalanche.ensemble",
    ]),
    ("The constitutive laws", [
        "landlab_avalanche.physics",
        "landlab_avalanche.physics.earth_pressure",
        "landlab_avalanche.physics.yield_criteria",
        "landlab_avalanche.physics.yield_set",
        "landlab_avalanche.physics.friction",
    ]),
    ("Exact solutions", [
        "landlab_avalanche.analytic",
    ]),
    ("Internals: the numerical scheme", [
        "landlab_avalanche.numerics",
        "landlab_avalanche.numerics.solver",
        "landlab_avalanche.numerics.terrain",
        "landlab_avalanche.numerics.dams",
        "landlab_avalanche.numerics.codes",
    ]),
]

#: Compiled kernels: their module docstrings describe the method; their functions are not an API.
KERNEL_MODULES = [
    "landlab_avalanche.numerics.advection",
    "landlab_avalanche.numerics.plastic",
    "landlab_avalanche.numerics.exchange",
    "landlab_avalanche.numerics.rest",
    "landlab_avalanche.numerics.sources",
    "landlab_avalanche.numerics.state",
    "landlab_avalanche.numerics.wet_region",
    "landlab_avalanche.numerics.reconstruct",
    "landlab_avalanche.numerics.fluxes",
    "landlab_avalanche.physics._yield_set",
    "landlab_avalanche.physics._earth_pressure",
]

#: A constant whose value prints longer than this is shown without its value.
LONGEST_VALUE = 120


def _importable(names):
    found = []
    for name in names:
        try:
            found.append(importlib.import_module(name))
        except ImportError:  # e.g. a module the lead has not merged yet
            continue
    return found


def _unlisted():
    """Public modules of the package that no section lists (a module added since): they still get a page."""
    import landlab_avalanche

    listed = {m for _, ms in SECTIONS for m in ms} | set(KERNEL_MODULES)
    names = [info.name for info in pkgutil.walk_packages(landlab_avalanche.__path__, "landlab_avalanche.")
             if info.name not in listed and not any(part.startswith("_") for part in info.name.split("."))]
    return _importable(sorted(names))


def _attribute_docs(module):
    try:
        analyzer = ModuleAnalyzer.for_module(module.__name__)
        return {name: "\n".join(lines).strip() for (_, name), lines in analyzer.find_attr_docs().items()}
    except Exception:  # compiled module: no source to analyse
        return {}


def _public(module):
    """(name, object, kind) of the module's public names; kind is "class", "function" or "data"."""
    docs = _attribute_docs(module)
    if hasattr(module, "__all__"):
        names = list(module.__all__)
    else:
        names = [n for n, o in vars(module).items() if not n.startswith("_") and (
            ((inspect.isclass(o) or inspect.isfunction(o)) and getattr(o, "__module__", None) == module.__name__)
            or n in docs)]
    public = []
    for name in names:
        obj = getattr(module, name)
        if inspect.ismodule(obj):
            continue
        kind = "class" if inspect.isclass(obj) else "function" if callable(obj) else "data"
        public.append((name, obj, kind))
    return public


def _home(obj, kind, module, name):
    """What identifies one object across modules."""
    if kind == "data" and isinstance(obj, (str, int, float, bool)) or obj is None:
        return (module.__name__, name)  # immutable scalars may be shared by equal values: not identity
    return id(obj)


def _title(module):
    summary = (inspect.getdoc(module) or "").strip().splitlines()
    first = summary[0].rstrip(".") if summary else ""
    return first.removeprefix(f"{module.__name__}: ")  # the package's docstring starts with its name


def _write(path, lines):
    """Write the page unless it already holds that text, so that Sphinx reads again only what changed."""
    text = "\n".join(lines)
    if not path.exists() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")


def _page_name(module_name):
    return module_name


def write_pages(outdir):
    """Write ``outdir/index.rst`` and one page per module.

    Returns the documented names of the classes that inherit from another
    class of the package (AvalancheFlow from its mixins): their pages show the
    members they inherit from those, not those of Landlab's ``Component``.
    """
    outdir = pathlib.Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    sections = [(title, _importable(names)) for title, names in SECTIONS]
    others = _unlisted()
    if others:
        sections.append(("Other modules", others))
    modules = [m for _, ms in sections for m in ms]
    # the shortest public path of every object
    where = {}
    for module in sorted(modules, key=lambda m: (m.__name__.count("."), modules.index(m))):
        for name, obj, kind in _public(module):
            where.setdefault(_home(obj, kind, module, name), f"{module.__name__}.{name}")
    docs_of = {}
    for module in modules:
        for name, text in _attribute_docs(module).items():
            docs_of.setdefault(id(getattr(module, name, None)), text)
    written, stubs, with_package_bases = [], set(), []
    for module in modules:
        title = module.__name__
        lines = [title, "=" * len(title), "", f".. automodule:: {module.__name__}", "   :no-members:", ""]
        own = {"class": [], "function": [], "data": []}
        elsewhere = []
        for name, obj, kind in _public(module):
            full = f"{module.__name__}.{name}"
            documented = where[_home(obj, kind, module, name)]
            (own[kind] if documented == full else elsewhere).append((name, obj, kind, documented))
            if documented == full and kind != "data":
                stubs.add(f"{full}.rst")
            if documented == full and kind == "class" and any(
                    base.__module__.startswith("landlab_avalanche") for base in obj.__mro__[1:]):
                with_package_bases.append(full)
        for kind, heading in (("class", "Classes"), ("function", "Functions")):
            if own[kind]:
                lines += [heading, "-" * len(heading), "", ".. autosummary::", "   :toctree: generated",
                          "   :nosignatures:", ""]
                lines += [f"   {name}" for name, *_ in own[kind]]
                lines += [""]
        if own["data"]:
            lines += ["Constants", "---------", ""]
            local_docs = _attribute_docs(module)
            for name, obj, _, _ in own["data"]:
                lines += [f".. autodata:: {name}"]
                if len(repr(obj)) > LONGEST_VALUE:
                    lines += ["   :no-value:"]
                lines += [""]
                if name not in local_docs and id(obj) in docs_of:
                    lines += ["   " + line for line in docs_of[id(obj)].splitlines()] + [""]
        if elsewhere:
            lines += ["Also exported here", "------------------", "", "Documented under the path given:", ""]
            for name, obj, kind, documented in elsewhere:
                role = {"class": "class", "function": "func", "data": "data"}[kind]
                lines += [f"- ``{name}``: :py:{role}:`{documented}`"]
            lines += [""]
        path = outdir / f"{_page_name(module.__name__)}.rst"
        _write(path, lines)
        written.append(path)
    kernels = _importable(KERNEL_MODULES)
    lines = ["Compiled kernels", "================", "",
             "The Cython modules of ``landlab_avalanche.numerics`` and ``landlab_avalanche.physics``, compiled "
             "when the package is installed. Their functions are the solver's internals, not an API; "
             "their module docstrings describe the method.", ""]
    for module in kernels:
        title = module.__name__
        lines += [title, "-" * len(title), "", f".. automodule:: {module.__name__}", "   :no-members:", ""]
    path = outdir / "kernels.rst"
    _write(path, lines)
    written.append(path)
    index = ["API reference", "=============", "",
             "Every public module, class and function of the package, from its docstrings (numpydoc). "
             "What a module makes public is its ``__all__``, or else what it defines without a leading "
             "underscore; an object exported by several modules is documented once, under its shortest path.",
             ""]
    for title, mods in sections:
        if not mods:
            continue
        index += [title, "-" * len(title), "", ".. toctree::", "   :maxdepth: 1", "   :hidden:", ""]
        index += [f"   {_page_name(m.__name__)}" for m in mods]
        if title.startswith("Internals"):
            index += ["   kernels"]
        index += [""]
        index += [f"- :doc:`{_page_name(m.__name__)}`: {_title(m)}" for m in mods]
        if title.startswith("Internals"):
            index += ["- :doc:`kernels`: the compiled modules' docstrings"]
        index += [""]
    path = outdir / "index.rst"
    _write(path, index)
    written.append(path)
    # pages of modules and objects that are gone (autosummary writes the stubs, never removes them)
    for stale in outdir.glob("*.rst"):
        if stale not in written:
            stale.unlink()
    for stale in (outdir / "generated").glob("*.rst"):
        if stale.name not in stubs:
            stale.unlink()
    return with_package_bases
