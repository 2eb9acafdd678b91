"""Chapter 4 figures (simulation sets 1-4) drawn from ``simulate`` artefacts, one module per
figure family: :mod:`.motion` (task-space speed and acceleration, position near the place
point), :mod:`.torques`, :mod:`.elastic` (elastic coordinates), :mod:`.spectra`,
:mod:`.error_norms` and :mod:`.blends` (set 4's blend lengths); :mod:`.runs` superposes the
runs of a set.

Same conventions as :mod:`adeptsim.plot.common`: each ``fig_sim_*(sim_artifacts, out, ...)``
writes a PNG and returns its path, ``fig_sim_*.draw(sim_artifacts, ...)`` returns the
:class:`~matplotlib.figure.Figure`; artefacts may be :class:`~adeptsim.artifacts.Artifact`
objects or paths to ``simulate.h5`` files, and every label comes from the artefacts' resolved
cases (``case_yaml``).

The thesis superposes the 12 runs of a set (3 paths x 4 motion laws) in every figure:
colour = motion law (:data:`adeptsim.plot.style.LAW_COLOURS`), line style = path
(- Lamé, -- clothoid, : polar, as in the captions of figures 4.4-4.17; the extended blends of
set 4 get dash-dot variants).  The legend is split accordingly (proxy artists, one column per
key) and sits below the panels, so that no legend covers a curve.  Lines are thin; the desired
motion, where drawn, is a wide grey line under the coloured actual motion.

:data:`adeptsim.plot.registry.SIM_FIGURES` maps the thesis figure ids ``fig_4_3`` ...
``fig_4_18`` to these functions with the presets of each figure.
"""
