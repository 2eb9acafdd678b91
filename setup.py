"""Build hook of the one compiled piece, the engine's sequential loops (see README,
"Why a C extension"): one extension module from the C files of src/adeptsim/dynamics/engine/.
Everything else is in pyproject.toml.  The extension is optional: if no C compiler is present,
the install still succeeds and adeptsim uses its numpy recurrence.
``ADEPTSIM_REQUIRE_ENGINE=1`` (``make test``, CI) makes a failed build fail the install."""

import os

from setuptools import Extension, setup

REQUIRE_ENGINE = os.environ.get("ADEPTSIM_REQUIRE_ENGINE", "") == "1"
ENGINE = "src/adeptsim/dynamics/engine/"
SOURCES = ["module.c", "linalg.c", "geometry.c", "newmark.c", "rigid.c", "stepping.c"]

setup(ext_modules=[Extension("adeptsim.dynamics._engine", [ENGINE + s for s in SOURCES],
                             depends=[ENGINE + "engine.h"], extra_compile_args=["-O3"],
                             optional=not REQUIRE_ENGINE)])
