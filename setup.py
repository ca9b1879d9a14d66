"""Build of the compiled kernels: Cython modules in landlab_avalanche/numerics, compiled at install."""
from Cython.Build import cythonize
from setuptools import Extension, setup

MODULES = ("state", "wet_region")

extensions = [
    Extension(f"landlab_avalanche.numerics.{name}", [f"landlab_avalanche/numerics/{name}.pyx"]) for name in MODULES
]

setup(ext_modules=cythonize(extensions, language_level=3))
