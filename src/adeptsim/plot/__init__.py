"""Figures of the thesis drawn from adeptsim artefacts (matplotlib, Agg backend).

Importing :mod:`adeptsim` never imports matplotlib: only ``import adeptsim.plot`` does.
Every ``fig_*`` function takes artefacts (:class:`~adeptsim.artifacts.Artifact` objects or
paths to ``.h5`` files), writes one PNG and returns its path; ``fig_x.draw(...)`` takes the
same arguments without ``out`` and returns the :class:`matplotlib.figure.Figure` instead.
:data:`FIGURES` maps thesis figure ids (``"fig_3_5"``) to the functions (:mod:`.registry`).

One module per figure family: :mod:`.path_figures` (blends, motion laws, task space),
:mod:`.joint_figures` (rigid inverse kinematics and its spectra), :mod:`.modal_figures`
(natural frequencies over the workspace and along the cycle), the package :mod:`.sim`
(chapter 4 simulation figures); :mod:`.style` is the style of them all (settings, colours,
units, labels) and :mod:`.common` their plumbing (artefacts in, PNG out).
"""

from .joint_figures import fig_joint_space, fig_spectra_compare
from .modal_figures import fig_frequencies_along, fig_frequency_map, fig_payload
from .path_figures import fig_blends, fig_profiles, fig_task_space
from .registry import FIGURE_INPUTS, FIGURES

__all__ = [
    "FIGURES",
    "FIGURE_INPUTS",
    "fig_blends",
    "fig_profiles",
    "fig_task_space",
    "fig_joint_space",
    "fig_spectra_compare",
    "fig_frequency_map",
    "fig_payload",
    "fig_frequencies_along",
]
