"""Reports over artefacts: the thesis's tables (ours / thesis / deviation, a verdict per
table), figures, and the CSV gathering of ``--json`` metrics for sweeps."""
