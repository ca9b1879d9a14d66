"""Build of the compiled kernels: Cython modules of landlab_avalanche, compiled at install.

OpenMP (``prange``) is used where the C compiler accepts ``-fopenmp``;
elsewhere the same kernels compile serial (a ``prange`` without OpenMP
runs as a plain loop), with the same results.
"""
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile

from Cython.Build import cythonize
from setuptools import Extension, setup

MODULES = (
    "physics._earth_pressure",
    "physics._yield_set",
    *(f"numerics.{name}" for name in ("state", "wet_region", "sources", "rest", "reconstruct", "fluxes", "advection",
                                      "exchange", "plastic")),
)


def openmp_flags():
    """``-fopenmp`` if the C compiler builds and links a small OpenMP program with it, else no flag."""
    if os.environ.get("LANDLAB_AVALANCHE_NO_OPENMP"):
        return []
    compiler = (sysconfig.get_config_var("CC") or "cc").split()[0]
    if shutil.which(compiler) is None:
        return []
    with tempfile.TemporaryDirectory() as tmp:
        source = os.path.join(tmp, "omp.c")
        with open(source, "w") as f:
            f.write("#include <omp.h>\nint main(void) { return omp_get_max_threads() > 0 ? 0 : 1; }\n")
        try:
            done = subprocess.run([compiler, "-fopenmp", source, "-o", os.path.join(tmp, "omp")],
                                  capture_output=True, timeout=60)
        except (OSError, subprocess.SubprocessError):
            return []
    if done.returncode != 0:
        print("setup.py: the C compiler has no OpenMP; the kernels are built serial", file=sys.stderr)
        return []
    return ["-fopenmp"]


flags = openmp_flags()
extensions = [
    Extension(
        f"landlab_avalanche.{name}",
        [f"landlab_avalanche/{name.replace('.', '/')}.pyx"],
        extra_compile_args=flags,
        extra_link_args=flags,
    )
    for name in MODULES
]

setup(ext_modules=cythonize(extensions, language_level=3))
