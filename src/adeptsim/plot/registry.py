"""Thesis figure id -> figure function, for every figure of the thesis that adeptsim draws.

:data:`FIGURES` holds chapters 2 and 3 and figures 4.2, 4.9 (frequencies along the cycle);
:data:`SIM_FIGURES` the simulation figures 4.3-4.8 and 4.10-4.18, each called with the
``simulate`` artefacts of one set.  ``*_INPUTS`` say which artefacts each figure expects.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

from .common import preset
from .joint_figures import fig_joint_space, fig_spectra_compare
from .modal_figures import fig_frequencies_along, fig_frequency_map, fig_payload
from .path_figures import fig_blends, fig_profiles, fig_task_space
from .sim.blends import fig_sim_blends_compare
from .sim.elastic import fig_sim_elastic
from .sim.error_norms import fig_sim_error_norms
from .sim.motion import fig_sim_position, fig_sim_task_space
from .sim.spectra import fig_sim_spectra
from .sim.torques import fig_sim_torques

__all__ = ["FIGURES", "FIGURE_INPUTS", "SIM_FIGURES", "SIM_FIGURE_INPUTS"]

#: Thesis figure id -> function (``FIGURES["fig_2_11"](grid_artefact, "f2.png")``).
FIGURES: dict[str, Callable[..., Path]] = {
    "fig_2_10": preset(fig_frequency_map, mode=0, figure="2.10"),
    "fig_2_11": preset(fig_frequency_map, mode=1, figure="2.11"),
    "fig_2_12": preset(fig_frequency_map, mode=2, figure="2.12"),
    "fig_2_13": preset(fig_payload, figure="2.13"),
    "fig_3_5": preset(fig_blends, figure="3.5"),
    "fig_3_6": preset(fig_blends, figure="3.6"),
    "fig_3_7": preset(fig_profiles, figure="3.7"),
    "fig_3_8": preset(fig_task_space, figure="3.8"),
    "fig_3_9": preset(fig_task_space, figure="3.9"),
    "fig_3_10": preset(fig_task_space, figure="3.10"),
    "fig_3_11": preset(fig_joint_space, figure="3.11"),
    "fig_3_12": preset(fig_joint_space, figure="3.12"),
    "fig_3_13": preset(fig_joint_space, figure="3.13"),
    "fig_3_14": preset(fig_spectra_compare, figure="3.14"),
    "fig_3_15": preset(fig_spectra_compare, figure="3.15"),
    "fig_3_16": preset(fig_spectra_compare, figure="3.16"),
    "fig_4_2": preset(fig_frequencies_along, figure="4.2"),
    "fig_4_9": preset(fig_frequencies_along, figure="4.9"),
}

#: What each figure id expects (stage of the artefacts and the runs that make them).
FIGURE_INPUTS: dict[str, str] = {
    "fig_2_10": "one `modal --grid N` artefact (mode 0)",
    "fig_2_11": "one `modal --grid N` artefact (mode 1)",
    "fig_2_12": "one `modal --grid N` artefact (mode 2)",
    "fig_2_13": "`modal --grid N --payload M` artefacts for M = 0, 1, 10, 100 kg",
    "fig_3_5": "path artefacts: lame, clothoid, polar with d = e = 25 mm",
    "fig_3_6": "path artefacts: lame and clothoid with d = 25 mm, e = 44.5 mm (clothoid: e <= 44.49 mm)",
    "fig_3_7": "profile artefacts: poly7, bangbang, trapezoid 1/4, trapezoid 1/8 at t_f = 1 s",
    "fig_3_8": "profile artefacts: the 4 laws on the Lamé path (matrix.sh)",
    "fig_3_9": "profile artefacts: the 4 laws on the clothoid path (matrix.sh)",
    "fig_3_10": "profile artefacts: the 4 laws on the polar path (matrix.sh)",
    "fig_3_11": "ik artefacts: the 4 laws on the Lamé path (matrix.sh)",
    "fig_3_12": "ik artefacts: the 4 laws on the clothoid path (matrix.sh)",
    "fig_3_13": "ik artefacts: the 4 laws on the polar path (matrix.sh)",
    "fig_3_14": "ik artefacts: poly7 on lame, clothoid, polar (t_f = 1 s)",
    "fig_3_15": "ik artefacts: poly7 Lamé at t_f = 1, 0.5, 0.25 s",
    "fig_3_16": "ik artefacts: poly7 Lamé with d = e = 25, 12.5, 6.25 mm (the thesis prints 6.125)",
    "fig_4_2": "`modal --along` artefacts of set1 (0.1 kg) for lame, clothoid, polar",
    "fig_4_9": "`modal --along` artefacts of set2 (6 kg) for lame, clothoid, polar",
}


#: Thesis figure id -> function (``SIM_FIGURES["fig_4_4"](set1_artefacts, "f.png")``).
SIM_FIGURES: dict[str, Callable[..., Path]] = {
    "fig_4_3": preset(fig_sim_task_space, figure="4.3"),
    "fig_4_4": preset(fig_sim_torques, figure="4.4"),
    "fig_4_5": preset(fig_sim_elastic, kind="bending", figure="4.5"),
    "fig_4_6": preset(fig_sim_elastic, kind="axial", figure="4.6"),
    "fig_4_7": preset(fig_sim_spectra, figure="4.7"),
    "fig_4_8": preset(fig_sim_error_norms, figure="4.8"),
    "fig_4_10": preset(fig_sim_task_space, figure="4.10"),
    "fig_4_11": preset(fig_sim_torques, figure="4.11"),
    "fig_4_12": preset(fig_sim_elastic, kind="bending", figure="4.12"),
    "fig_4_13": preset(fig_sim_elastic, kind="axial", figure="4.13"),
    "fig_4_14": preset(fig_sim_spectra, fmax=300.0, figure="4.14"),  # 6 kg: nothing above ~250 Hz
    "fig_4_15": preset(fig_sim_error_norms, figure="4.15"),
    "fig_4_16": preset(fig_sim_position, figure="4.16"),
    "fig_4_17": preset(fig_sim_task_space, figure="4.17"),
    "fig_4_18": preset(fig_sim_blends_compare, fmax=300.0, figure="4.18"),
}

#: What each figure id expects (``simulate`` artefacts of ``cases/thesis/matrix.sh simulate SET``).
SIM_FIGURE_INPUTS: dict[str, str] = {
    "fig_4_3": "simulate artefacts of set1.yaml: 3 paths x 4 laws (matrix.sh)",
    "fig_4_4": "simulate artefacts of set1.yaml: 3 paths x 4 laws (matrix.sh)",
    "fig_4_5": "simulate artefacts of set1.yaml (bending, proximal links)",
    "fig_4_6": "simulate artefacts of set1.yaml (tension-compression, distal links)",
    "fig_4_7": "simulate artefacts of set1.yaml; modal= the `modal --along` artefacts of set 1 to shade f1, f2",
    "fig_4_8": "simulate artefacts of set1.yaml",
    "fig_4_10": "simulate artefacts of set2.yaml: 3 paths x 4 laws (matrix.sh)",
    "fig_4_11": "simulate artefacts of set2.yaml",
    "fig_4_12": "simulate artefacts of set2.yaml (bending, proximal links)",
    "fig_4_13": "simulate artefacts of set2.yaml (tension-compression, distal links; thesis caption of 4.13)",
    "fig_4_14": "simulate artefacts of set2.yaml; modal= the `modal --along` artefacts of set 2 to shade f1, f2 "
                "(drawn to 300 Hz: nothing above ~250 Hz with 6 kg)",
    "fig_4_15": "simulate artefacts of set2.yaml",
    "fig_4_16": "simulate artefacts of set3.yaml",
    "fig_4_17": "simulate artefacts of set3.yaml",
    "fig_4_18": "simulate artefacts of set4 (lame, clothoid from set2.yaml; lame_ext, clothoid_ext from set4.yaml; "
                "poly7 drawn); modal= the `modal --along` artefacts of set 2; drawn to 300 Hz",
}
