"""Build hook of the one compiled piece, the sequential Newmark recurrence (see README,
"Why a C extension").  Everything else is in pyproject.toml.  ``optional=True``: if no C
compiler is present, the install still succeeds and adeptsim uses its numpy recurrence."""

from setuptools import Extension, setup

setup(ext_modules=[Extension("adeptsim.dynamics._engine", ["src/adeptsim/dynamics/_engine.c"],
                             extra_compile_args=["-O3"], optional=True)])
