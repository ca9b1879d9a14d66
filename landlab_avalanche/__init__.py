"""landlab_avalanche: rapid granular mass flows (avalanches, dry debris) as a Landlab component."""
import os

# The compiled kernels run their rows on OpenMP threads (prange; OMP_NUM_THREADS
# sets how many).  Between two parallel regions an idle thread spins a while,
# then sleeps; waking a sleeping one costs tens of microseconds (on a virtual
# machine more), and a stage of the implicit solve opens some 20 regions.
# GNU OpenMP's default spin (300 000) makes two processes on the same cores 5x
# slower (two runs at once, 2 cores: 79 s each against 15 s); sleeping at once
# (OMP_WAIT_POLICY=PASSIVE) wastes the second thread (13.9 s alone, one thread
# 13.2 s); 300 spins keep most of the gain alone (11.8 s) and cost nothing
# when two runs share the cores (15.5 s each).  examples.mountain_path at 10 m,
# benchmarks/real_size.py, AMD EPYC with 2 vCPUs.  LLVM's OpenMP (a clang
# build) reads KMP_BLOCKTIME (ms) instead: 0, it sleeps at once, as before.  A
# user's OMP_WAIT_POLICY, GOMP_SPINCOUNT or KMP_BLOCKTIME wins.  Set before the
# OpenMP runtime starts.
if "OMP_WAIT_POLICY" not in os.environ:
    os.environ.setdefault("GOMP_SPINCOUNT", "300")
    os.environ.setdefault("KMP_BLOCKTIME", "0")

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
