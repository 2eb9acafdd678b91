"""The stages of the toolchain.  Importing this package registers every stage in
:data:`adeptsim.pipeline.STAGES`; each module holds one stage's ``run_<stage>`` function."""

from . import ik_stage, modal_stage, path_stage, profile_stage, simulate_stage  # noqa: F401  (registration side effect)
