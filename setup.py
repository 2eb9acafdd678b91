"""Build hook of the one compiled piece, the sequential Newmark recurrence (see README,
"Why a C extension").  Everything else is in pyproject.toml.  The extension is optional: if no
C compiler is present, the install still succeeds and adeptsim uses its numpy recurrence.
``ADEPTSIM_REQUIRE_ENGINE=1`` (``make test``, CI) makes a failed build fail the install."""

import os

from setuptools import Extension, setup

REQUIRE_ENGINE = os.environ.get("ADEPTSIM_REQUIRE_ENGINE", "") == "1"

setup(ext_modules=[Extension("adeptsim.dynamics._engine", ["src/adeptsim/dynamics/_engine.c"],
                             extra_compile_args=["-O3"], optional=not REQUIRE_ENGINE)])
