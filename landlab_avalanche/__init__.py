"""landlab_avalanche: rapid granular mass flows (avalanches, dry debris) as a Landlab component."""
import os

# The compiled kernels run their rows on OpenMP threads (prange; OMP_NUM_THREADS
# sets how many).  OpenMP's default spin-waiting makes two such processes on
# the same cores 30x slower; waiting passively costs nothing measurable alone.
# Set before the OpenMP runtime starts.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

from . import analytic
from .component import AvalancheFlow
from .coupling import AvalancheDeposition, AvalancheRelease
from .physics import (
    EARTH_PRESSURE_MODELS,
    YIELD_CRITERIA,
    earth_pressure_coefficients,
    generalized_friction_coefficient,
    savage_hutter_coefficients,
)

__version__ = "0.1.0"

#: The Landlab components this package provides.
COMPONENTS = (AvalancheFlow, AvalancheRelease, AvalancheDeposition)

__all__ = [
    "AvalancheDeposition",
    "AvalancheFlow",
    "AvalancheRelease",
    "COMPONENTS",
    "EARTH_PRESSURE_MODELS",
    "YIELD_CRITERIA",
    "analytic",
    "earth_pressure_coefficients",
    "generalized_friction_coefficient",
    "savage_hutter_coefficients",
]
