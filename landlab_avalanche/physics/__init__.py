"""Constitutive laws of the flowing mass: yield criteria, earth pressure and basal friction."""
from .earth_pressure import (
    EARTH_PRESSURE_MODELS,
    STRESS_SOLVES,
    earth_pressure_coefficients,
    savage_hutter_coefficients,
)
from .friction import coulomb_friction_deceleration
from .yield_criteria import (
    YIELD_CRITERIA,
    generalized_friction_coefficient,
    lode_shape_parameter,
)

__all__ = [
    "EARTH_PRESSURE_MODELS",
    "STRESS_SOLVES",
    "YIELD_CRITERIA",
    "coulomb_friction_deceleration",
    "earth_pressure_coefficients",
    "generalized_friction_coefficient",
    "lode_shape_parameter",
    "savage_hutter_coefficients",
]
