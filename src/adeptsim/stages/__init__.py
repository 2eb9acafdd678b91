"""The stages of the toolchain; each module ``<name>_stage.py`` holds one stage's ``run_<stage>``
function and registers it in :data:`adeptsim.stages.registry.STAGES` when imported
(:mod:`adeptsim.stages.registry`)."""
