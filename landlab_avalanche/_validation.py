"""Checks of scalar parameters that name the parameter, its value and what is allowed."""
import math


def as_number(name, value, units):
    """``value`` as a float, or a ValueError naming ``name`` and the expected ``units``."""
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: must be a number in {units} (got {value!r})") from None


def finite_positive(name, value, units, allow_zero=False):
    """A finite float > 0 (>= 0 with ``allow_zero``), else a ValueError naming the parameter."""
    value = as_number(name, value, units)
    if not math.isfinite(value) or value < 0.0 or (value == 0.0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name}: must be finite and {bound} {units} (got {value})")
    return value


def angle(name, value):
    """An angle strictly between 0 and 90 deg, else a ValueError naming the parameter."""
    value = as_number(name, value, "deg")
    if not (math.isfinite(value) and 0.0 < value < 90.0):
        raise ValueError(f"{name}: must lie strictly between 0 and 90 deg (got {value})")
    return value
