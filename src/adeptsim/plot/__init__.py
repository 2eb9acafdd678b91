"""Figures of the thesis drawn from adeptsim artefacts (matplotlib, Agg backend).

Importing :mod:`adeptsim` never imports matplotlib: only ``import adeptsim.plot`` does.
Every ``fig_*`` function takes artefacts (:class:`~adeptsim.artifacts.Artifact` objects or
paths to ``.h5`` files), writes one PNG and returns its path; ``fig_x.draw(...)`` takes the
same arguments without ``out`` and returns the :class:`matplotlib.figure.Figure` instead.
:data:`FIGURES` maps thesis figure ids (``"fig_3_5"``) to the functions.
"""

from .figures import (
    FIGURE_INPUTS,
    FIGURES,
    fig_blends,
    fig_frequencies_along,
    fig_frequency_map,
    fig_joint_space,
    fig_profiles,
    fig_spectra_compare,
    fig_task_space,
    fig_tool_mass,
)

__all__ = [
    "FIGURES",
    "FIGURE_INPUTS",
    "fig_blends",
    "fig_profiles",
    "fig_task_space",
    "fig_joint_space",
    "fig_spectra_compare",
    "fig_frequency_map",
    "fig_tool_mass",
    "fig_frequencies_along",
]
