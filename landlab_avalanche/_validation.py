"""Checks of parameters that name the parameter, its value and what is allowed.

The rule for numbers (the Python API): a numeric parameter takes a number, a
Python ``int`` or ``float``, a NumPy integer or floating scalar (``np.int64``,
``np.float64``, ...) or a 0-d numeric array.  A string is refused, never read
as a number: ``density="2000"`` is a ValueError that shows the string.  So is
a bool (``True`` is an ``int`` to Python, but never a density or an angle).
Only the parameters that take one value per node also take a string, as the
name of a node field (:func:`landlab_avalanche._inputs.node_values`).

:func:`finite_positive` and :func:`angle` also take a number written as text:
they are the checks of the command line (``cli.py``), whose arguments are
text.  The Python API uses the strict :func:`positive` and :func:`acute_angle`.

Values that are legal but probably a mistake (an angle in radians, a grid in
degrees) run, with a ``UserWarning`` from :func:`warn_if_radians` and
:func:`warn_if_small_cells`.
"""
import inspect
import math
import numbers
import os
import warnings

import numpy as np

#: Angles (deg) below which a friction angle is probably given in radians.  Every angle of the
#: legal range (0, 90) deg written in radians lies below pi / 2 = 1.571, hence below this bound,
#: while the friction angles of real flows, long-runout rock avalanches and submarine slides
#: included, lie above it.
SMALL_ANGLE = 2.0

#: Node spacing (m) below which a grid is probably in degrees rather than metres.  A DEM in
#: longitude and latitude has cells of 1e-5 to 1e-3 (0.04 to 3.6 arc-seconds); 1 cm cells are legal
#: (a laboratory chute) but rare in the field.
SMALL_CELL = 0.01

_PACKAGE_DIR = os.path.dirname(os.path.abspath(__file__)) + os.sep


def show(value):
    """Plain text of ``value`` for a message: NumPy scalars as the Python numbers they hold.

    ``repr`` of a NumPy scalar is ``np.float64(273550.0)`` (NumPy 2); a
    message should read ``273550.0``.  Strings keep their quotes, so that
    ``'2000'`` shows that a string was given; tuples and lists are shown
    element by element.

    Examples
    --------
    >>> import numpy as np
    >>> from landlab_avalanche._validation import show
    >>> show(np.float64(273550.0)), show("2000"), show((np.int64(3), 2.5)), show([np.float32(0.5)])
    ('273550.0', "'2000'", '(3, 2.5)', '[0.5]')
    """
    if isinstance(value, np.generic):
        return repr(value.item())
    if isinstance(value, tuple):
        inner = ", ".join(show(v) for v in value)
        return f"({inner},)" if len(value) == 1 else f"({inner})"
    if isinstance(value, list):
        return "[" + ", ".join(show(v) for v in value) + "]"
    return repr(value)


def _what(value):
    """``value`` named with its kind, for a message saying it is not a number."""
    if isinstance(value, (str, bytes)):
        return f"the string {value!r}"
    if isinstance(value, (bool, np.bool_)):
        return f"the bool {bool(value)}"
    if value is None:
        return "None"
    if isinstance(value, np.ndarray):
        return f"an array of shape {value.shape} (dtype {value.dtype})"
    return f"{type(value).__name__} {show(value)}"


def _units(units):
    return "(-)" if units == "(-)" else f"in {units}"


def as_number(name, value, units):
    """``value`` as a float if it is a number, else a ValueError naming ``name`` and the ``units``.

    A number is an ``int``, a ``float``, a NumPy integer or floating scalar
    or a 0-d numeric array; a string or a bool is not (see the module's rule).

    Examples
    --------
    >>> import numpy as np
    >>> from landlab_avalanche._validation import as_number
    >>> as_number("density", np.int64(2000), "kg/m3")
    2000.0
    >>> as_number("density", "2000", "kg/m3")
    Traceback (most recent call last):
    ...
    ValueError: density: must be a number in kg/m3, got the string '2000'
    """
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
        value = value[()]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name}: must be a number {_units(units)}, got {_what(value)}")
    return float(value)


def real_array(name, value, units, allowed=None):
    """``value``, a number or an array_like of numbers, as a float ndarray, else a ValueError naming ``name``.

    Strings, bools and arrays of them are refused (a list of numbers written
    as text is not read as numbers). ``allowed`` replaces "a number or an
    array of numbers in ``units``" in the message.

    Examples
    --------
    >>> from landlab_avalanche._validation import real_array
    >>> real_array("x", [1, 2.5], "m")
    array([1. , 2.5])
    >>> real_array("x", ["1", "2.5"], "m")
    Traceback (most recent call last):
    ...
    ValueError: x: must be a number or an array of numbers in m, got list ['1', '2.5']
    """
    allowed = allowed or f"a number or an array of numbers {_units(units)}"
    refused = ValueError(f"{name}: must be {allowed}, got {_what(value)}")
    if isinstance(value, (str, bytes, bool, np.bool_)):
        raise refused
    try:
        values = np.asarray(value)
        if values.dtype.kind == "O":
            if not all(isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_)) for v in values.ravel()):
                raise refused
            values = values.astype(float)
    except (TypeError, ValueError):
        raise refused from None
    if values.dtype.kind not in "iuf":
        raise refused
    return values.astype(float)


def positive(name, value, units, allow_zero=False):
    """A finite number > 0 (>= 0 with ``allow_zero``) as a float, else a ValueError naming the parameter."""
    value = as_number(name, value, units)
    if not math.isfinite(value) or value < 0.0 or (value == 0.0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name}: must be finite and {bound} {units} (got {value})")
    return value


def acute_angle(name, value):
    """A number of degrees strictly between 0 and 90 as a float, else a ValueError naming the parameter."""
    value = as_number(name, value, "deg")
    if not (math.isfinite(value) and 0.0 < value < 90.0):
        raise ValueError(f"{name}: must lie strictly between 0 and 90 deg (got {value})")
    return value


def parse_number(name, value, units):
    """``value`` as a float, also when it is a number written as text (a command-line argument)."""
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            raise ValueError(f"{name}: must be a number {_units(units)} (got {value!r})") from None
    return as_number(name, value, units)


def finite_positive(name, value, units, allow_zero=False):
    """:func:`positive` that also takes text, for the command line (``cli.py``); the Python API uses :func:`positive`."""
    return positive(name, parse_number(name, value, units), units, allow_zero=allow_zero)


def angle(name, value):
    """:func:`acute_angle` that also takes text, for the command line (``cli.py``); the Python API uses :func:`acute_angle`."""
    return acute_angle(name, parse_number(name, value, "deg"))


def warn(message):
    """A UserWarning, shown at the first caller outside this package (the user's line)."""
    frame = inspect.currentframe().f_back
    level = 2
    while frame is not None and frame.f_code.co_filename.startswith(_PACKAGE_DIR):
        frame = frame.f_back
        level += 1
    warnings.warn(message, UserWarning, stacklevel=level)


def warn_if_radians(name, values):
    """Warn if an angle (deg), or any of an array of them, is below :data:`SMALL_ANGLE` (probably radians).

    Parameters
    ----------
    name : str
        The parameter.
    values : float or ndarray
        The angle (deg), or the angles at the nodes where they are used (one
        warning for all of them, with how many are small and the smallest).

    Examples
    --------
    >>> import warnings
    >>> from landlab_avalanche._validation import warn_if_radians
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     warn_if_radians("internal_friction_angle", 0.61)
    ...     warn_if_radians("internal_friction_angle", 35.0)
    >>> [str(w.message).split(":")[0] for w in caught]
    ['internal_friction_angle']
    """
    values = np.asarray(values, dtype=float)
    small = values < SMALL_ANGLE
    if not np.any(small):
        return
    hint = (
        "is legal but unusual for this angle; looks like radians? Angles are in degrees "
        "(np.degrees converts radians)"
    )
    if values.ndim == 0:
        value = float(values)
        warn(f"{name}: {value} deg {hint}: {value} rad would be {math.degrees(value):.4g} deg")
    else:
        count, smallest = int(np.count_nonzero(small)), float(values[small].min())
        warn(
            f"{name}: {count} of {values.size} core nodes are below {SMALL_ANGLE} deg (smallest {smallest} deg), "
            f"which {hint}: {smallest} rad would be {math.degrees(smallest):.4g} deg"
        )


def warn_if_small_cells(dx, dy, where="grid"):
    """Warn if a node spacing (m) is below :data:`SMALL_CELL`: the DEM is probably in degrees.

    Examples
    --------
    >>> import warnings
    >>> from landlab_avalanche._validation import warn_if_small_cells
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     warn_if_small_cells(4.5e-5, 4.5e-5)
    ...     warn_if_small_cells(5.0, 5.0)
    >>> len(caught), "degrees?" in str(caught[0].message)
    (1, True)
    """
    dx, dy = float(dx), float(dy)
    if min(dx, dy) < SMALL_CELL:
        warn(
            f"{where}: node spacing dx = {dx}, dy = {dy} m is below {SMALL_CELL} m (1 cm): legal, but a DEM in "
            "degrees? Longitude/latitude cells are about 1e-5 to 1e-3, and a model in metres then sees slopes "
            "of almost 90 deg: reproject the DEM to a projected CRS in metres"
        )
