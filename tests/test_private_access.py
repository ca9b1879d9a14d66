"""No module of landlab_avalanche reads another object's private attribute (issue 23).

A private name (one underscore, or two without the closing pair) belongs to
the object or module that defines it.  The modules of the package reach
other objects through public methods and properties only: ``obj._x`` is
flagged unless ``obj`` is ``self``, ``cls`` or ``super()``, and so are
``getattr(obj, "_x")`` (and ``setattr``, ``hasattr``, ``delattr``) and
``from module import _x``.  Importing a private module of the package
(``from ._validation import positive``, ``from . import _inputs``) is not a
private read: such a module is the package's own.  The tests are not
scanned (they may look inside on purpose).
"""
import ast
import pathlib

import pytest

import landlab_avalanche

PACKAGE = pathlib.Path(landlab_avalanche.__file__).parent

#: (file, what it reads) -> why it may stay: none.  An entry that no longer matches a read fails the test.
ALLOWED = {}

_ATTRIBUTE_FUNCTIONS = ("getattr", "setattr", "hasattr", "delattr")


def _private(name):
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def _own(node):
    """Whether ``node`` is the object itself: ``self``, ``cls`` or ``super()``."""
    if isinstance(node, ast.Name):
        return node.id in ("self", "cls")
    return isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "super"


def _is_module(path, node, name):
    """Whether ``from <node.module> import name`` in ``path`` imports a module of the package (not a name in one)."""
    if node.level == 0:
        if not (node.module or "").startswith("landlab_avalanche"):
            return False
        base = PACKAGE.parent.joinpath(*node.module.split("."))
    else:
        base = path.parent
        for _ in range(node.level - 1):
            base = base.parent
        if node.module:
            base = base.joinpath(*node.module.split("."))
    return (base / f"{name}.py").exists() or (base / f"{name}.pyx").exists() or (base / name).is_dir()


def private_reads(path, source=None):
    """(line, what) of every read of another object's private name in the module at ``path`` (or ``source``, as it)."""
    tree = ast.parse(path.read_text() if source is None else source, str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and _private(node.attr) and not _own(node.value):
            yield node.lineno, ast.unparse(node)
        elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in _ATTRIBUTE_FUNCTIONS
              and len(node.args) >= 2 and isinstance(node.args[1], ast.Constant)
              and isinstance(node.args[1].value, str) and _private(node.args[1].value) and not _own(node.args[0])):
            yield node.lineno, ast.unparse(node)
        elif isinstance(node, ast.ImportFrom):
            for alias in node.names:
                if _private(alias.name) and not _is_module(path, node, alias.name):
                    yield node.lineno, f"from {'.' * node.level}{node.module or ''} import {alias.name}"


def _all_reads():
    reads = []
    for path in sorted(PACKAGE.rglob("*.py")):
        name = path.relative_to(PACKAGE).as_posix()
        reads.extend((name, line, what) for line, what in private_reads(path))
    return reads


def test_no_module_reads_another_objects_private_names():
    found = [f"{name}:{line}: {what}" for name, line, what in _all_reads() if (name, what) not in ALLOWED]
    assert not found, "private names read from outside their object:\n" + "\n".join(found)


def test_every_allowed_read_is_still_there():
    present = {(name, what) for name, line, what in _all_reads()}
    stale = sorted(set(ALLOWED) - present)
    assert not stale, f"allowed reads that the code no longer has (remove them from ALLOWED): {stale}"


@pytest.mark.parametrize("source, expected", [
    ("flow._state()", ["flow._state"]),
    ("self._a + cls._b + super()._c", []),
    ("x.__class__", []),
    ("x.__hidden", ["x.__hidden"]),
    ("getattr(flow, '_g')", ["getattr(flow, '_g')"]),
    ("getattr(self, '_g', None)", []),
    ("from .plot import _show_or_save, hillshade", ["from .plot import _show_or_save"]),
    ("from ._validation import positive", []),
    ("from . import _inputs", []),
    ("from .physics import _yield_set", []),  # a compiled module of the package is a module too
    ("from landlab_avalanche.io.dem import _read_tif", ["from landlab_avalanche.io.dem import _read_tif"]),
])
def test_the_scan_finds_what_it_should(source, expected):
    found = [what for line, what in private_reads(PACKAGE / "probe.py", source)]  # as a module at the top
    assert found == expected
